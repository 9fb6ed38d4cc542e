headtrack_stage(track SOURCES background.cpp front_end.cpp profile.cpp pose_csv.cpp rig.cpp tracker.cpp training.cpp arbitration.cpp
                lamstar_recognizer.cpp
                STAGES base calib io lamstar net prediction pyramid rectify scan shading smoothing stereo train
                LIBS headtrack::kernels opencv_core opencv_imgproc opencv_imgcodecs PRIVATE_LIBS fmt::fmt)
