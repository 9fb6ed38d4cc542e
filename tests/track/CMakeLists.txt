headtrack_add_test(test_tracker SOURCES test_tracker.cpp LIBS headtrack::stages LABELS unit)
headtrack_add_test(test_front_end SOURCES test_front_end.cpp LIBS headtrack::stages LABELS unit)
# Locking a static and a returning user on the tune split's hard scenes (skips without the shared data).
headtrack_add_test(test_lock_grid SOURCES test_lock_grid.cpp LIBS headtrack::stages LABELS integration)
