headtrack_add_test(test_shading SOURCES test_shading_calibration.cpp LIBS headtrack::stages LABELS unit)
headtrack_add_test(test_shading_cli SOURCES test_calibrate_shading_cli.cpp LIBS headtrack::stages
                   LABELS "unit;integration")
