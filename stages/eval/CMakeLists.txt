headtrack_stage(eval SOURCES evaluation.cpp report.cpp truth.cpp STAGES base io track
                LIBS opencv_core opencv_imgcodecs PRIVATE_LIBS fmt::fmt)
