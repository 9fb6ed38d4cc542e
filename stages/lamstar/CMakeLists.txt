headtrack_stage(lamstar SOURCES layout.cpp preprocess.cpp network.cpp model.cpp model_file.cpp scan.cpp
                STAGES io net pyramid LIBS headtrack::kernels opencv_core opencv_imgproc)
