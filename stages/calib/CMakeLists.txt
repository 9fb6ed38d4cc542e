target_sources(headtrack_stages PRIVATE atomic_file.cpp chessboard.cpp stereo_calibration.cpp)
