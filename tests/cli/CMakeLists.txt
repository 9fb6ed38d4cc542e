# The command line as a user meets it: exit statuses, error lines, --quiet/--verbose, the tracker config
# command and its documentation in README.md.
headtrack_add_test(test_cli SOURCES test_cli.cpp LIBS headtrack::stages LABELS unit)
target_compile_definitions(test_cli PRIVATE HEADTRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
