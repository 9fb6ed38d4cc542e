headtrack_stage(smoothing SOURCES median_filter.cpp LIBS opencv_core)
