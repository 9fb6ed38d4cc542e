add_test(NAME architecture COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -DSTAGE_DEPS=${PROJECT_BINARY_DIR}/architecture/stage_deps.txt -P ${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.cmake)
add_test(NAME architecture_selftest
         COMMAND ${CMAKE_COMMAND} -DFIXTURES=${CMAKE_CURRENT_SOURCE_DIR}/fixtures
                 -DCHECK=${CMAKE_CURRENT_SOURCE_DIR}/check_architecture.cmake -P ${CMAKE_CURRENT_SOURCE_DIR}/selftest.cmake)
set_tests_properties(architecture architecture_selftest PROPERTIES LABELS unit)
