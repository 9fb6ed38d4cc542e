# flow/: the ONLY code that includes oneTBB flow-graph headers; all graph wiring lives here
# (tests/arch checks it). The serial runner shares the node bodies with the graph.
target_sources(headtrack_engine PRIVATE bodies.cpp graph_runner.cpp memory_source.cpp)
target_link_libraries(headtrack_engine PUBLIC headtrack::stages TBB::tbb)
