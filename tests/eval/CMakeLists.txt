headtrack_add_test(test_eval SOURCES test_evaluation.cpp test_truth.cpp LIBS headtrack::stages LABELS unit)
headtrack_add_test(test_eval_cli SOURCES test_eval_cli.cpp LIBS headtrack::stages LABELS "unit;integration")
