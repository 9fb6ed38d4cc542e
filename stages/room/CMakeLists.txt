headtrack_stage(room SOURCES room.cpp fuser.cpp STAGES io LIBS opencv_core PRIVATE_LIBS fmt::fmt)
