# The LAMSTAR detector (stages/lamstar): layout and pre-processing on synthetic windows; training,
# detection and the model file on real faces in real backgrounds (shared data; skips without it).
headtrack_add_test(test_lamstar SOURCES test_lamstar.cpp ../scan/face_scenes.cpp LIBS headtrack::stages
                   LABELS integration TIMEOUT 600)
# `train --recognizer lamstar` and `track --recognizer lamstar` through the CLI on simulated recordings.
headtrack_add_test(test_lamstar_cli SOURCES test_lamstar_cli.cpp LIBS headtrack::stages LABELS e2e TIMEOUT 900)
