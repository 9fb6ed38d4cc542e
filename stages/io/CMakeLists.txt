headtrack_stage(io SOURCES atomic_file.cpp frame_source.cpp image_file.cpp recording.cpp video_source.cpp
                           image_source.cpp paced_source.cpp yaml.cpp
                LIBS opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio PRIVATE_LIBS fmt::fmt)
