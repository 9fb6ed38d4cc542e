headtrack_add_test(test_net SOURCES test_som_bank.cpp test_training.cpp test_bank_image.cpp
                       test_head_tracker_gradient.cpp LIBS headtrack::stages LABELS unit)
