# The headtrack receiver library: the packets' layout, encoding and decoding (headtrack/packet.hpp) and a
# UDP receiver for the headtrack packet (headtrack/receiver.hpp). C++17 and the standard library only,
# so other projects can build on it; installed with the program (cmake --install): headers, the static
# library, a CMake package (find_package(headtrack) -> headtrack::receiver) and a pkg-config file
# (headtrack.pc). The engine's UDP output encodes with the same code.
add_library(headtrack_receiver STATIC packet.cpp receiver.cpp)
add_library(headtrack::receiver ALIAS headtrack_receiver)
target_include_directories(headtrack_receiver PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                     $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(headtrack_receiver PUBLIC cxx_std_17)
set_target_properties(headtrack_receiver PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME receiver
                                                    OUTPUT_NAME headtrack_receiver)
target_link_libraries(headtrack_receiver PRIVATE $<BUILD_INTERFACE:headtrack_warnings>)

include(CMakePackageConfigHelpers)
install(TARGETS headtrack_receiver EXPORT headtrackTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/headtrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(_ht_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/headtrack)
install(EXPORT headtrackTargets NAMESPACE headtrack:: DESTINATION ${_ht_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/headtrackConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/headtrackConfig.cmake INSTALL_DESTINATION ${_ht_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/headtrackConfigVersion.cmake
                                 COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/headtrackConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/headtrackConfigVersion.cmake
        DESTINATION ${_ht_cmake_dir})
# The .pc file finds its prefix from where it lies (${pcfiledir}), so an installed tree can move.
file(RELATIVE_PATH HEADTRACK_PC_TO_PREFIX /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
string(REGEX REPLACE "/$" "" HEADTRACK_PC_TO_PREFIX "${HEADTRACK_PC_TO_PREFIX}")
configure_file(${PROJECT_SOURCE_DIR}/cmake/headtrack.pc.in ${CMAKE_CURRENT_BINARY_DIR}/headtrack.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/headtrack.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
