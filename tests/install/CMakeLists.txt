# The packets as their users meet them, end to end: opentrack's UDP input (a receiver that parses as
# opentrack's tracker-udp does) gets opentrack's convention, and an installed headtrack (cmake --install
# into a temporary prefix) serves a downstream project built with find_package(headtrack) and with
# pkg-config, which receives the packets of a real run. About 30 s (a 512-frame training, two builds).
headtrack_add_test(test_install SOURCES test_install.cpp LIBS headtrack::stages headtrack::receiver
                   opencv_imgcodecs opencv_imgproc LABELS integration TIMEOUT 600)
target_compile_definitions(test_install PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           HEADTRACK_CMAKE="${CMAKE_COMMAND}" HEADTRACK_CXX="${CMAKE_CXX_COMPILER}")
