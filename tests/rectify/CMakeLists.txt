headtrack_add_test(test_rectify SOURCES test_rectifier.cpp LIBS headtrack::stages LABELS unit)
