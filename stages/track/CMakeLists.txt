target_sources(headtrack_stages PRIVATE background.cpp front_end.cpp profile.cpp pose_csv.cpp rig.cpp tracker.cpp training.cpp)
