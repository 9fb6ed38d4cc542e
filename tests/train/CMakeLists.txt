headtrack_add_test(test_train SOURCES test_training.cpp LIBS headtrack::stages LABELS unit)
# Trains three 512-frame recordings (PNG, PGM, PGM copied by `record`) and compares their banks, and a
# 128-frame one with `train --banks 2` and `--add`; runs the
# headtrack program (build it first: a plain `ninja` does).
headtrack_add_test(test_train_formats SOURCES test_training_formats.cpp LIBS headtrack::stages LABELS integration)
