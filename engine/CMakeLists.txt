# The engine, one library per folder:
#   core/    frames, pooled buffers, clocks, per-frame latency records and their log
#   output/  the UDP packets and their sender
#   flow/    the ONLY code that includes oneTBB (PRIVATE to it): the graph, the serial runner, the
#            tracking session that track, demo, the tests and the benchmarks build
#   view/    the live page over HTTP and its tap on the session's frames
# Headers are included as "engine/<folder>/file.hpp". engine/ uses stages/, never the reverse.
find_package(fmt REQUIRED)
add_subdirectory(core)
add_subdirectory(output)
add_subdirectory(flow)
add_subdirectory(view)

# The whole engine, for the programs and tests that use it all.
add_library(headtrack_engine INTERFACE)
target_link_libraries(headtrack_engine INTERFACE headtrack_engine_core headtrack_engine_output headtrack_engine_flow
                                           headtrack_engine_view)
add_library(headtrack::engine ALIAS headtrack_engine)
