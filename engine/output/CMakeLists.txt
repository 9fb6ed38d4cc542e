add_subdirectory(receiver)
add_library(headtrack_engine_output STATIC packets.cpp udp_sender.cpp dds_output.cpp)
target_link_libraries(headtrack_engine_output PUBLIC headtrack_engine_core headtrack::receiver
                                              PRIVATE headtrack_dds_types fmt::fmt headtrack_warnings)
add_library(headtrack::engine_output ALIAS headtrack_engine_output)

# The DDS types (ROS 2's PoseStamped and headtrack's TrackState), C code from Cyclone's idlc. Its
# header is for dds_output.cpp and the tests that read the topics with Cyclone's C API.
idlc_generate(TARGET headtrack_dds_idl FILES msg/headtrack_dds.idl DEFAULT_EXTENSIBILITY final)
add_library(headtrack_dds_types STATIC)
target_link_libraries(headtrack_dds_types PRIVATE headtrack_dds_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(headtrack_dds_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
