headtrack_stage(shading SOURCES shading_correction.cpp shading_calibration.cpp STAGES io
                LIBS headtrack::kernels opencv_core opencv_imgproc opencv_imgcodecs PRIVATE_LIBS fmt::fmt)
