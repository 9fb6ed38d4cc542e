headtrack_add_test(test_train SOURCES test_training.cpp LIBS headtrack::stages LABELS unit)
