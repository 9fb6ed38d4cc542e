headtrack_stage(room SOURCES room.cpp fuser.cpp room_calibration.cpp STAGES io calib LIBS opencv_core
                PRIVATE_LIBS opencv_calib3d fmt::fmt)
