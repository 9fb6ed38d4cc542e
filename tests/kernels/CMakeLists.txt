headtrack_add_test(test_kernels SOURCES test_kernels.cpp test_cpu.cpp LIBS headtrack::kernels LABELS "unit;kernels")
