headtrack_add_test(test_io_recording SOURCES test_recording.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
headtrack_add_test(test_io_sources SOURCES test_sources.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
