headtrack_add_test(test_io_recording SOURCES test_recording.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
headtrack_add_test(test_io_sources SOURCES test_sources.cpp test_paced_source.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
# Runs the headtrack program: build it first (a plain `ninja` does).
headtrack_add_test(test_io_record_cli SOURCES test_record_cli.cpp LIBS headtrack::stages GTest::gmock LABELS e2e)
headtrack_add_test(test_io_strict_input SOURCES test_strict_input.cpp test_atomic_output.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
