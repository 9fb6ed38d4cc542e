add_subdirectory(receiver)
add_library(headtrack_engine_output STATIC packets.cpp udp_sender.cpp)
target_link_libraries(headtrack_engine_output PUBLIC headtrack_engine_core headtrack::receiver PRIVATE fmt::fmt headtrack_warnings)
add_library(headtrack::engine_output ALIAS headtrack_engine_output)
