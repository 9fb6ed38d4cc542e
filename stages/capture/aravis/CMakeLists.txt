# GigE Vision and USB3 Vision cameras through Aravis (inputs aravis:LEFT,RIGHT and aravis-sbs:CAM), and
# Aravis's fake GigE Vision cameras serving a recording (headtrack fake-cameras, the live tests).
headtrack_camera_backend(aravis SOURCES aravis_source.cpp fake_cameras.cpp trigger_moments.cpp LIBS PkgConfig::ARAVIS)
