# headtrack demo end to end: from the shared data, through the fetch path with stand-in npm and apt-get
# (no network), and its errors. About 30 s on a loaded 2-core machine (two --quick runs).
headtrack_add_test(test_demo SOURCES test_demo.cpp LIBS headtrack::stages LABELS integration)
