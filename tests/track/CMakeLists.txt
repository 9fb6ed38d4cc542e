headtrack_add_test(test_tracker SOURCES test_tracker.cpp LIBS headtrack::stages LABELS unit)
