headtrack_stage(prediction SOURCES linear_predictor.cpp pose_predictor.cpp LIBS opencv_core)
