target_sources(headtrack_stages PRIVATE window_scorer.cpp recognition_scan.cpp window_search.cpp background_test.cpp)
