target_sources(headtrack_engine PRIVATE frame_pool.cpp latency_record.cpp latency_log.cpp)
