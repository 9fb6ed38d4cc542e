# The vocabulary every stage shares (Side, Mode) and the real-time scheduling of the threads that carry
# frames (capture backends' stream threads, the fake cameras, the engine's reading and worker threads).
headtrack_stage(base SOURCES vocabulary.cpp realtime.cpp LIBS Threads::Threads)
