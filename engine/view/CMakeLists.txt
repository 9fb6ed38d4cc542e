# view/: the live page (HTTP, loopback by default) and its tap on the session's frames; after flow in
# the engine's order (tests/arch). cpp-httplib is Debian's libcpp-httplib-dev (0.11, compiled library).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(headtrack_engine_view STATIC live_view.cpp page.cpp probe_square.cpp recording_view.cpp scene.cpp
                                           server.cpp training_view.cpp)
target_link_libraries(headtrack_engine_view PUBLIC headtrack_engine_flow headtrack::stages opencv_core
                                            PRIVATE PkgConfig::HTTPLIB opencv_imgcodecs fmt::fmt headtrack_warnings)
add_library(headtrack::engine_view ALIAS headtrack_engine_view)
