headtrack_add_test(test_profiling SOURCES test_percentiles.cpp test_latency_log_reader.cpp test_latency_report.cpp test_svg_plot.cpp
                   LIBS headtrack::profiling headtrack::engine LABELS unit)
