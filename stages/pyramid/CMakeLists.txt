headtrack_stage(pyramid SOURCES pyramid.cpp LIBS opencv_core opencv_imgproc)
