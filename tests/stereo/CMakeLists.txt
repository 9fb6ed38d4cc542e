headtrack_add_test(test_stereo SOURCES test_stereo_matcher.cpp test_triangulation.cpp LIBS headtrack::stages
                   LABELS unit)
headtrack_add_test(test_stereo_middlebury SOURCES test_stereo_middlebury.cpp LIBS headtrack::stages
                   LABELS "unit;integration")
