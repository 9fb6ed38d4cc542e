headtrack_add_test(test_capture_unit SOURCES test_capture_unit.cpp test_roi_planner.cpp LIBS headtrack::stages GTest::gmock LABELS unit)
if(HEADTRACK_WITH_ARAVIS)
  headtrack_add_test(test_capture_aravis_unit SOURCES test_aravis_unit.cpp test_stream_guard.cpp LIBS headtrack::input LABELS unit)
  # Fake GigE Vision cameras in a network namespace (needs root; skips otherwise). Bounded: each test
  # waits a few seconds at most.
  headtrack_add_test(test_capture_live SOURCES test_capture_live.cpp LIBS headtrack::stages headtrack::engine_flow GTest::gmock
                     LABELS integration TIMEOUT 240)
  target_compile_definitions(test_capture_live PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Its fake cameras are `headtrack fake-cameras` processes.
  add_dependencies(test_capture_live headtrack)
endif()
if(HEADTRACK_WITH_ARAVIS)
  # Live tracking end to end: fake cameras at 200 fps -> headtrack track -> UDP, poses against truth,
  # without regions of interest, with them, and with them at a higher frame rate (--roi-fps) (about a
  # minute; skips without root).
  headtrack_add_test(test_live_track SOURCES test_live_track.cpp
                     LIBS headtrack::stages headtrack::engine headtrack::profiling opencv_imgcodecs GTest::gmock
                     LABELS "integration;slow" TIMEOUT 170)
  target_compile_definitions(test_live_track PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_live_track headtrack)
endif()
if(HEADTRACK_WITH_ARAVIS)
  # Training from live cameras end to end (train --input aravis:... --view --keep-recording): fake cameras
  # at 25 fps serving a simulated training recording, the training page over HTTP and in Chromium, Ctrl-C; 30-60 s.
  # Skips without root (a network namespace) or the shared data (a real face).
  headtrack_add_test(test_live_train SOURCES test_live_train.cpp LIBS headtrack::stages LABELS integration
                     TIMEOUT 300)
  target_compile_definitions(test_live_train PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(test_live_train headtrack)
endif()
