# GigE Vision and USB3 Vision cameras through Aravis (inputs aravis:LEFT,RIGHT and aravis-sbs:CAM), and
# Aravis's fake GigE Vision cameras serving a recording (headtrack fake-cameras, the live tests).
headtrack_camera_backend(aravis SOURCES aravis_source.cpp aravis_util.cpp buffer_lending.cpp camera.cpp fake_cameras.cpp reconnection.cpp
                                        region_policy.cpp regions.cpp stream_guard.cpp trigger_moments.cpp LIBS PkgConfig::ARAVIS)
