find_package(fmt REQUIRED)

add_library(headtrack_bench
  kernel_benchmarks.cpp
  report.cpp
  ceiling_avx2.cpp
  ceiling_avx512.cpp)
headtrack_isa_source(ceiling_avx2.cpp avx2)
headtrack_isa_source(ceiling_avx512.cpp avx512)
target_include_directories(headtrack_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(headtrack_bench
  PUBLIC benchmark::benchmark
  PRIVATE headtrack::kernels opencv_core opencv_imgproc opencv_calib3d fmt::fmt headtrack_warnings)

add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE headtrack_bench)

# The whole pipeline, graph against serial (issue 5), through the tracking session; it simulates and
# trains with the library.
add_executable(bench_pipeline bench_pipeline.cpp)
target_link_libraries(bench_pipeline PRIVATE benchmark::benchmark headtrack::engine headtrack::profiling
                                             opencv_imgcodecs fmt::fmt headtrack_warnings)
target_compile_definitions(bench_pipeline PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# Training time (issues 4, 19): simulates the README's training recording through stages/sim, then trains
# from it as PNG and as PGM; the lossless formats' decoding times.
add_executable(bench_training bench_training.cpp)
target_link_libraries(bench_training PRIVATE benchmark::benchmark headtrack::engine headtrack::profiling fmt::fmt
                                             opencv_imgcodecs opencv_videoio headtrack_warnings)
target_compile_definitions(bench_training PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# Prediction of the head's position (issue 17): the tracker's poses on simulated recordings, every
# motion model against the simulator's truth T ms ahead. Accuracy, not time.
add_executable(bench_prediction bench_prediction.cpp)
target_link_libraries(bench_prediction PRIVATE headtrack_bench headtrack::engine headtrack::profiling fmt::fmt
                                               headtrack_warnings)
target_compile_definitions(bench_prediction PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# Detector-only mode (thesis 5.3.3, issue 18): the SOM detector network trained on many people, the
# LAMSTAR detector, OpenCV's Haar and LBP cascades and YuNet on the same simulated frames.
add_executable(bench_detectors bench_detectors.cpp)
target_link_libraries(bench_detectors PRIVATE benchmark::benchmark headtrack::stages headtrack::profiling
                                              opencv_imgcodecs fmt::fmt headtrack_warnings)
target_compile_definitions(bench_detectors PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# The SOM and LAMSTAR recognizers on the same simulated recordings (issue 18).
add_executable(bench_recognizers bench_recognizers.cpp)
target_link_libraries(bench_recognizers PRIVATE benchmark::benchmark headtrack::engine headtrack::profiling fmt::fmt
                                                headtrack_warnings)
target_compile_definitions(bench_recognizers PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# Camera -> subscriber latency of the DDS output beside UDP's (issue 20): a receiver for a live track run.
add_executable(dds_udp_latency dds_udp_latency.cpp)
target_link_libraries(dds_udp_latency PRIVATE headtrack::engine_output Threads::Threads fmt::fmt headtrack_warnings)

# Recognition (issue 13): the scan against the exhaustive scan, the thesis's recognizer-only protocol and
# the recognition frame against OpenCV's detectors, on the held-out report split of the hard scenes.
add_executable(bench_recognition bench_recognition.cpp)
target_link_libraries(bench_recognition PRIVATE benchmark::benchmark headtrack::stages headtrack::profiling fmt::fmt
                                                headtrack_warnings)
target_include_directories(bench_recognition PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(bench_recognition PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# Several recognizers per side (issue 17 item 4): lock rate, first lock and recognition time with K = 1,
# 2, 3 recognizer banks per side on the hard scenes.
add_executable(bench_banks bench_banks.cpp)
target_link_libraries(bench_banks PRIVATE benchmark::benchmark headtrack::stages headtrack::profiling fmt::fmt
                                          headtrack_warnings)
target_include_directories(bench_banks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(bench_banks PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")

# Locking a static and a returning user (issue 13 item 2): the lock grid and the re-lock runs of
# trials/lock_grid.hpp on both splits of the hard scenes. Counts, not time.
add_executable(bench_lock bench_lock.cpp)
target_link_libraries(bench_lock PRIVATE headtrack::stages headtrack::profiling fmt::fmt headtrack_warnings)
target_include_directories(bench_lock PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(bench_lock PRIVATE HEADTRACK_DATA_DEFAULT="${PROJECT_SOURCE_DIR}/../shared/data")
