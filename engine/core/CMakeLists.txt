add_library(headtrack_engine_core STATIC frame_pool.cpp latency_record.cpp latency_log.cpp threading.cpp)
target_include_directories(headtrack_engine_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(headtrack_engine_core PUBLIC headtrack::base headtrack::io opencv_core Threads::Threads
                                            PRIVATE fmt::fmt headtrack_warnings)
add_library(headtrack::engine_core ALIAS headtrack_engine_core)
