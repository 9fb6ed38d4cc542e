headtrack_stage(calib SOURCES chessboard.cpp stereo_calibration.cpp STAGES io
                LIBS opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d PRIVATE_LIBS fmt::fmt)
