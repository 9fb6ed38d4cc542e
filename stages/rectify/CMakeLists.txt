headtrack_stage(rectify SOURCES rectifier.cpp STAGES calib LIBS opencv_core opencv_imgproc opencv_calib3d)
