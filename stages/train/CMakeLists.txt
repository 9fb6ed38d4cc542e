headtrack_stage(train SOURCES elliptical_head_tracker.cpp training_collector.cpp STAGES net scan
                LIBS headtrack::kernels opencv_core opencv_imgproc)
