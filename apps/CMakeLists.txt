add_subdirectory(headtrack)
