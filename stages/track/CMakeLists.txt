target_sources(headtrack_stages PRIVATE front_end.cpp profile.cpp pose_csv.cpp rig.cpp tracker.cpp training.cpp)
