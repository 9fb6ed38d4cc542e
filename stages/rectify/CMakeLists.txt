target_sources(headtrack_stages PRIVATE rectifier.cpp)
