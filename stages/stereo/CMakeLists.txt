target_sources(headtrack_stages PRIVATE stereo_matcher.cpp triangulation.cpp)
