headtrack_add_test(test_prediction SOURCES test_linear_predictor.cpp test_pose_predictor.cpp LIBS headtrack::stages LABELS unit)
