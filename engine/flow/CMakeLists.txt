# flow/: the ONLY code that includes oneTBB (tests/arch checks it); all graph wiring lives here. The
# serial runner shares the node bodies with the graph.
add_library(headtrack_engine_flow STATIC bodies.cpp deferred_recognition.cpp graph_runner.cpp memory_source.cpp region_feedback.cpp session.cpp)
target_link_libraries(headtrack_engine_flow PUBLIC headtrack_engine_core headtrack_engine_output headtrack::stages
                                            PRIVATE TBB::tbb fmt::fmt headtrack_warnings)
add_library(headtrack::engine_flow ALIAS headtrack_engine_flow)
