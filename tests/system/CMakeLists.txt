# A fresh machine has every system file the code names: each /usr/share path in the sources belongs to a
# package scripts/deps installs (scripts/check-system-files, dpkg -S); and the check fails where one does
# not (a package list without opencv-data and opencv-doc).
add_test(NAME check_system_files COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-system-files)
add_test(NAME check_system_files_names_a_missing_package
         COMMAND env "HEADTRACK_DEPS_PACKAGES=cmake libopencv-dev debian-archive-keyring"
                 ${PROJECT_SOURCE_DIR}/scripts/check-system-files)
set_tests_properties(check_system_files PROPERTIES LABELS unit)
set_tests_properties(check_system_files_names_a_missing_package PROPERTIES LABELS unit
                     PASS_REGULAR_EXPRESSION "NOT IN scripts/deps  /usr/share/opencv4/haarcascades/[^\n]*belongs to opencv-data")
