headtrack_add_test(test_shading SOURCES test_shading_calibration.cpp LIBS headtrack::stages LABELS unit)
