# Every subfolder with a CMakeLists.txt is a test suite; headtrack_add_test() registers a GoogleTest
# program with CTest labels (unit, kernels, integration, e2e, slow).

# Where the third-party data lives: ../shared/data beside the checkout, or HEADTRACK_DATA.
set(HEADTRACK_TEST_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party test data folder")

add_library(headtrack_test_support STATIC support/test_support.cpp)
target_include_directories(headtrack_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(headtrack_test_support PUBLIC HEADTRACK_TEST_DATA_DEFAULT="${HEADTRACK_TEST_DATA}"
                           HEADTRACK_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_link_libraries(headtrack_test_support PUBLIC GTest::gtest)

function(headtrack_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE headtrack_test_support GTest::gtest_main ${T_LIBS} headtrack_warnings)
  if(HEADTRACK_SANITIZE STREQUAL "thread")
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support/tsan_test_support.cpp)
    target_link_libraries(${name} PRIVATE opencv_core)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  # One CTest test per program (gtest_discover_tests of CMake 3.25 cannot carry several labels).
  add_test(NAME ${name} COMMAND ${name})
  # A program whose every test skipped (no data, no network namespace) shows as Skipped, not Passed;
  # under HEADTRACK_REQUIRE_DATA=1 (CI) those tests fail instead (support/test_support.hpp).
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT}
                                          SKIP_REGULAR_EXPRESSION "headtrack-tests: every test of this program skipped")
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _test_dirs)
foreach(dir ${_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
