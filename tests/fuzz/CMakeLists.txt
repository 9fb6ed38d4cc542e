# libFuzzer targets for every loader (issue 14), built only in a clang tree configured with
# -DHEADTRACK_SANITIZE=fuzzer (ASan + UBSan + libFuzzer's coverage): `cmake --build DIR --target fuzzers`.
# tests/fuzz/run_fuzzers.py makes their seed corpora from the test fixtures and runs each for a bounded
# time (.ci/run); tests/fuzz/regressions/NAME/ keeps the inputs that once failed. Each links only the
# libraries of its loader, so the fuzz tree builds no more than they need.
if(NOT HEADTRACK_SANITIZE STREQUAL "fuzzer")
  return()
endif()
find_package(fmt REQUIRED)
add_custom_target(fuzzers)
function(headtrack_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp ${ARGN})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers fuzz_${name})
endfunction()
headtrack_fuzzer(recording)
target_link_libraries(fuzz_recording PRIVATE headtrack::io opencv_imgcodecs)
headtrack_fuzzer(frame_image)
target_link_libraries(fuzz_frame_image PRIVATE headtrack::io opencv_imgcodecs)
headtrack_fuzzer(calibration)
target_link_libraries(fuzz_calibration PRIVATE headtrack::calib)
headtrack_fuzzer(bank_image)
target_link_libraries(fuzz_bank_image PRIVATE headtrack::net opencv_imgcodecs)
headtrack_fuzzer(profile)
target_link_libraries(fuzz_profile PRIVATE headtrack::track opencv_imgcodecs)
headtrack_fuzzer(tracker_config)
target_link_libraries(fuzz_tracker_config PRIVATE headtrack::track headtrack::shading opencv_imgcodecs)
headtrack_fuzzer(truth_poses)
target_link_libraries(fuzz_truth_poses PRIVATE headtrack::eval)
headtrack_fuzzer(scene)
target_link_libraries(fuzz_scene PRIVATE headtrack::sim opencv_imgcodecs)
# The latency report's sources themselves (the profiling library brings the whole engine and every stage).
set(_p ${PROJECT_SOURCE_DIR}/profiling)
headtrack_fuzzer(latency_log ${_p}/latency_log.cpp ${_p}/percentiles.cpp ${_p}/svg_plot.cpp ${_p}/latency_report.cpp
                 ${_p}/machine.cpp)
target_link_libraries(fuzz_latency_log PRIVATE headtrack::engine_core headtrack::kernels fmt::fmt opencv_core)
