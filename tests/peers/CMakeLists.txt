# Peer detectors on real photographs (shared data; skips without it) and their model-file errors.
headtrack_add_test(test_peers SOURCES test_peers.cpp LIBS headtrack::stages LABELS integration)
