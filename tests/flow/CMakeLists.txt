# The flow graph against the serial runner (also run under TSan in CI: label threads; about 15 s, and
# 3 min under TSan, hence the timeout).
headtrack_add_test(test_flow_graph SOURCES test_graph_runner.cpp
                   LIBS headtrack::engine headtrack::profiling opencv_imgcodecs LABELS unit threads TIMEOUT 900)
# The CLI end to end (trains a 512-frame profile: integration, not under TSan).
headtrack_add_test(test_track_cli SOURCES test_track_cli.cpp LIBS headtrack::stages opencv_imgcodecs opencv_imgproc LABELS integration)
# The tracking session: outputs, poses equal to the runners', stopping, refusals (trains a 512-frame
# profile in process).
headtrack_add_test(test_session SOURCES test_session.cpp
                   LIBS headtrack::engine headtrack::profiling GTest::gmock LABELS integration)
# The window-only front end against the full-frame one: the same poses bit for bit on varied
# recordings, serial and on the graph (trains two 128-frame profiles in process).
headtrack_add_test(test_window_front_end SOURCES test_window_front_end.cpp
                   LIBS headtrack::engine LABELS integration)
# The user database (track --user all): three ORL users trained on 128 frames, a real UDP receiver.
headtrack_add_test(test_user_database SOURCES test_user_database.cpp
                   LIBS headtrack::stages headtrack::receiver GTest::gmock LABELS integration)
# Several users at once (track --max-users): two ORL users trained on 128 frames crossing, a stranger,
# real UDP receivers, per-user evaluation against the truth.
headtrack_add_test(test_multi_user SOURCES test_multi_user.cpp
                   LIBS headtrack::stages headtrack::receiver GTest::gmock LABELS integration)
