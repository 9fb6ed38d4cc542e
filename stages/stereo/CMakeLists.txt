target_sources(headtrack_stages PRIVATE plane_refine.cpp stereo_matcher.cpp triangulation.cpp)
