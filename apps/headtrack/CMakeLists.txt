find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
# One file per subcommand (cmd_NAME.cpp), each registering itself (cli.hpp). Commands that belong to a
# camera backend or to the benchmarks are built only with them.
file(GLOB _cmd_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
if(NOT HEADTRACK_BUILD_BENCH)
  list(REMOVE_ITEM _cmd_sources ${CMAKE_CURRENT_SOURCE_DIR}/cmd_bench_kernels.cpp)
endif()
if(NOT TARGET headtrack_capture_aravis)
  list(REMOVE_ITEM _cmd_sources ${CMAKE_CURRENT_SOURCE_DIR}/cmd_fake_cameras.cpp)
endif()
add_executable(headtrack main.cpp cli.cpp interrupt.cpp log.cpp progress.cpp sample_material.cpp view_page.cpp ${_cmd_sources})
target_compile_definitions(headtrack PRIVATE HEADTRACK_VERSION="${PROJECT_VERSION}")
# Every command file includes CLI11, whose header alone costs about 9 s of compiling at -O3: compiled in
# batches of six files, it is parsed 5 times instead of 25 (the build time of a fresh machine and CI).
set_target_properties(headtrack PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
target_link_libraries(headtrack PRIVATE headtrack::engine headtrack::engine_view headtrack::stages headtrack::kernels headtrack::profiling CLI11::CLI11 opencv_objdetect
                                        fmt::fmt spdlog::spdlog headtrack_warnings)
if(HEADTRACK_BUILD_BENCH)
  target_link_libraries(headtrack PRIVATE headtrack_bench)
endif()
# cmake --install: the program (the receiver library installs itself, engine/output/receiver).
install(TARGETS headtrack RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
