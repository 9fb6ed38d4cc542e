# Recognition trials on the simulator's hard scenes (issue 13): the scan against the exhaustive scan,
# the thesis's recognizer-only protocol (5.3.2), and how fast a static or returning user is locked.
# Above sim, which they draw their scenes from; the eval measures stay below sim, whose truth reader
# is eval's.
headtrack_stage(trials SOURCES recognition_check.cpp recognition_protocol.cpp lock_grid.cpp
                STAGES base calib io net pyramid scan sim track LIBS headtrack::kernels opencv_core opencv_imgcodecs
                PRIVATE_LIBS fmt::fmt)
