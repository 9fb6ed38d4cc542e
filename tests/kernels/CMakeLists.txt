headtrack_add_test(test_kernels SOURCES test_kernels.cpp test_cpu.cpp LIBS headtrack::kernels LABELS "unit;kernels")

find_program(OBJDUMP objdump REQUIRED)
add_test(NAME kernels_isa_leaks
         COMMAND ${CMAKE_COMMAND} -DOBJDUMP=${OBJDUMP} "-DOBJECTS=$<TARGET_OBJECTS:headtrack_kernels>"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_isa_leaks.cmake)
set_tests_properties(kernels_isa_leaks PROPERTIES LABELS "unit;kernels")
