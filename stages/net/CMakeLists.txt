target_sources(headtrack_stages PRIVATE som_bank.cpp training.cpp bank_image.cpp)
