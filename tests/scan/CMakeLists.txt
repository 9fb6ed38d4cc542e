headtrack_add_test(test_scan SOURCES test_scan.cpp LIBS headtrack::stages LABELS unit)
# Real faces in real backgrounds from the shared data folder (skips without it). About a minute of CPU:
# the exhaustive scan it compares against scores 55,000 windows a frame.
headtrack_add_test(test_scan_faces SOURCES test_scan_faces.cpp face_scenes.cpp LIBS headtrack::stages
                   LABELS integration TIMEOUT 900)
# The hard scenes of the tune split (every face set, sizes, roll, sensor effects, other people; skips
# without the shared data).
headtrack_add_test(test_scan_hard SOURCES test_scan_hard.cpp LIBS headtrack::stages LABELS integration TIMEOUT 900)
