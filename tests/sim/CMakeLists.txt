# objdetect: a Haar face detector checks the video person's reference point.
headtrack_add_test(test_sim SOURCES test_sim_render.cpp test_sim_scene.cpp LIBS headtrack::stages opencv_objdetect LABELS unit)
target_compile_definitions(test_sim PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
headtrack_add_test(test_sim_cli SOURCES test_sim_cli.cpp LIBS headtrack::stages LABELS "integration;e2e")
