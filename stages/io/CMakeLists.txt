target_sources(headtrack_stages PRIVATE atomic_file.cpp frame_source.cpp image_file.cpp recording.cpp video_source.cpp
                                        image_source.cpp)
