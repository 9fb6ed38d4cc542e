target_sources(headtrack_engine PRIVATE packets.cpp udp_sender.cpp)
