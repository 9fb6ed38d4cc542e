headtrack_add_test(test_profiling SOURCES test_percentiles.cpp test_latency_log_reader.cpp test_latency_report.cpp test_svg_plot.cpp
                   LIBS headtrack::profiling headtrack::engine LABELS unit)
# The latency page in a real browser: headless Chromium (Debian's chromium, scripts/deps) renders it and
# the chart of every stage on one scale is there, a bar pair per row. About 10 s.
headtrack_add_test(test_latency_page SOURCES test_latency_page.cpp
                   LIBS headtrack::profiling headtrack::engine opencv_imgcodecs LABELS integration)
