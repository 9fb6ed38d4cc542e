# Reports about measurements: the machine description for benchmark heads, the latency-log reader and the
# latency report generator (percentiles, Markdown table, HTML page with inline SVG plots).
find_package(fmt REQUIRED)
add_library(headtrack_profiling machine.cpp percentiles.cpp latency_log.cpp latency_probe.cpp svg_plot.cpp latency_report.cpp)
target_include_directories(headtrack_profiling PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(headtrack_profiling PUBLIC headtrack::kernels headtrack::engine headtrack::stages
                                          PRIVATE fmt::fmt opencv_core headtrack_warnings)
add_library(headtrack::profiling ALIAS headtrack_profiling)
