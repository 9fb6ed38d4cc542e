# The whole path on simulated recordings: simulate -> train -> background -> track -> eval (a few minutes).
headtrack_add_test(test_e2e_tracking SOURCES test_e2e_tracking.cpp LIBS headtrack::stages LABELS "e2e;slow")
