headtrack_add_test(test_net SOURCES test_som_bank.cpp test_training.cpp test_bank_image.cpp LIBS
                       headtrack::stages LABELS unit)
