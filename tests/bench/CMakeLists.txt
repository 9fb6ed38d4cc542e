# The benchmark programs' shared pieces (built with HEADTRACK_BUILD_BENCH).
if(TARGET headtrack_bench)
  headtrack_add_test(test_results_section SOURCES test_results_section.cpp LIBS headtrack_bench headtrack::stages
                     LABELS unit)
endif()
