headtrack_add_test(test_profiling SOURCES test_percentiles.cpp test_latency_log_reader.cpp test_latency_report.cpp test_svg_plot.cpp
                   LIBS headtrack::profiling headtrack::engine LABELS unit)
# The latency page in a real browser: headless Chromium (Debian's chromium, scripts/deps) renders it and
# the chart of every stage on one scale is there, a bar pair per row. About 10 s.
headtrack_add_test(test_latency_page SOURCES test_latency_page.cpp
                   LIBS headtrack::profiling headtrack::engine opencv_imgcodecs LABELS integration)
# The latency probe: its detector, report, page and flags (unit, about a second); and end to end on fake
# GigE Vision cameras whose image follows the square after a set delay (a few seconds; skips without root).
headtrack_add_test(test_latency_probe SOURCES test_latency_probe.cpp
                   LIBS headtrack::profiling headtrack::engine GTest::gmock LABELS unit)
add_dependencies(test_latency_probe headtrack)
if(HEADTRACK_WITH_ARAVIS)
  headtrack_add_test(test_latency_probe_live SOURCES test_latency_probe_live.cpp
                     LIBS headtrack::profiling headtrack::engine headtrack::stages GTest::gmock
                     LABELS integration TIMEOUT 120)
  target_compile_definitions(test_latency_probe_live PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_latency_probe_live headtrack)
endif()
# The probe's page in headless Chromium: each flip taken and reported drawn (a few seconds).
headtrack_add_test(test_latency_probe_page SOURCES test_latency_probe_page.cpp
                   LIBS headtrack::engine LABELS integration)
