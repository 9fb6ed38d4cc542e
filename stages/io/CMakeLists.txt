headtrack_stage(io SOURCES atomic_file.cpp frame_source.cpp image_file.cpp image_input.cpp image_source.cpp limits.cpp
                           paced_source.cpp recording.cpp strict_number.cpp text_input.cpp video_source.cpp
                           yaml_file.cpp yaml_subset.cpp
                LIBS opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio PRIVATE_LIBS fmt::fmt)
