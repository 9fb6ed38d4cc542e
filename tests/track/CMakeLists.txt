headtrack_add_test(test_tracker SOURCES test_tracker.cpp LIBS headtrack::stages LABELS unit)
headtrack_add_test(test_front_end SOURCES test_front_end.cpp LIBS headtrack::stages LABELS unit)
