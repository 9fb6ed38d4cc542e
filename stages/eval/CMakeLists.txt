headtrack_stage(eval SOURCES evaluation.cpp report.cpp truth.cpp recognition_check.cpp recognition_protocol.cpp
                STAGES base calib io net pyramid scan sim track LIBS headtrack::kernels opencv_core opencv_imgcodecs
                PRIVATE_LIBS fmt::fmt)
