target_sources(headtrack_stages PRIVATE evaluation.cpp report.cpp truth.cpp)
