# The live view (engine/view): its server and tap over real sockets (unit), and the page in headless
# Chromium over track --view and headtrack view (integration; trains a 512-frame profile).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB_TEST REQUIRED IMPORTED_TARGET cpp-httplib)
headtrack_add_test(test_view_http SOURCES test_view_http.cpp
                   LIBS headtrack::engine_view PkgConfig::HTTPLIB_TEST opencv_imgcodecs opencv_imgproc LABELS unit)
headtrack_add_test(test_view_browser SOURCES test_view_browser.cpp
                   LIBS headtrack::stages PkgConfig::HTTPLIB_TEST opencv_imgcodecs opencv_imgproc
                   LABELS integration TIMEOUT 900)
