# test_engine_core (frame pool, queue, lock-free ring, log writer) runs under TSan in CI too: label threads.
headtrack_add_test(test_engine_core SOURCES test_bounded_queue.cpp test_frame_pool.cpp test_latency_log.cpp
                   LIBS headtrack::engine LABELS unit threads)
headtrack_add_test(test_engine_output SOURCES test_packets.cpp test_udp.cpp LIBS headtrack::engine LABELS unit)
target_compile_definitions(test_engine_output PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
