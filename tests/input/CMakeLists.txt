headtrack_add_test(test_input SOURCES test_open_input.cpp LIBS headtrack::input GTest::gmock LABELS unit)
