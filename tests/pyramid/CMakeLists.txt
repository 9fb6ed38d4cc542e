headtrack_add_test(test_pyramid SOURCES test_pyramid.cpp LIBS headtrack::stages LABELS unit)
