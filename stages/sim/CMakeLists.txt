headtrack_stage(sim SOURCES scene.cpp rig.cpp trajectory.cpp appearance.cpp background.cpp sensor.cpp renderer.cpp
                            simulation.cpp blob_face.cpp scene_flags.cpp face_sets.cpp hard_scenes.cpp
                STAGES calib eval io peers LIBS headtrack::kernels opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
                PRIVATE_LIBS fmt::fmt)
