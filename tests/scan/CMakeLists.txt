headtrack_add_test(test_scan SOURCES test_scan.cpp LIBS headtrack::stages LABELS unit)
# Real faces in real backgrounds from the shared data folder (skips without it).
headtrack_add_test(test_scan_faces SOURCES test_scan_faces.cpp face_scenes.cpp LIBS headtrack::stages
                   LABELS "unit;integration")
