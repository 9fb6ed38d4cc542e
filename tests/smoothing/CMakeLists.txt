headtrack_add_test(test_smoothing SOURCES test_median_filter.cpp LIBS headtrack::stages LABELS unit)
