headtrack_add_test(test_capture_unit SOURCES test_capture_unit.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
if(HEADTRACK_WITH_ARAVIS)
  # Fake GigE Vision cameras in a network namespace (needs root; skips otherwise). Bounded: each test
  # waits a few seconds at most.
  headtrack_add_test(test_capture_live SOURCES test_capture_live.cpp LIBS headtrack::stages GTest::gmock
                     LABELS integration TIMEOUT 240)
  target_compile_definitions(test_capture_live PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Its fake cameras are `headtrack fake-cameras` processes.
  add_dependencies(test_capture_live headtrack)
endif()
