headtrack_stage(peers SOURCES face_detector.cpp cascade_detector.cpp yunet_detector.cpp
                STAGES io LIBS opencv_core opencv_imgproc opencv_objdetect opencv_dnn PRIVATE_LIBS fmt::fmt)
