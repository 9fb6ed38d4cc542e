target_sources(headtrack_stages PRIVATE scene.cpp rig.cpp trajectory.cpp appearance.cpp background.cpp sensor.cpp
                                        renderer.cpp simulation.cpp blob_face.cpp)
