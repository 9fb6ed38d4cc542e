headtrack_stage(scan SOURCES window_scorer.cpp recognition_scan.cpp window_search.cpp background_test.cpp
                detector_scan.cpp
                STAGES net LIBS headtrack::kernels opencv_core opencv_imgproc)
