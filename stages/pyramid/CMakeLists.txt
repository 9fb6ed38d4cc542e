target_sources(headtrack_stages PRIVATE pyramid.cpp)
