headtrack_add_test(test_calib SOURCES test_calib_file.cpp test_chessboard.cpp test_calibrate_cli.cpp LIBS headtrack::stages LABELS unit)
