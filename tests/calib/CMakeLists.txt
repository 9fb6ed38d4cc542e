headtrack_add_test(test_calib SOURCES test_calib_file.cpp test_chessboard.cpp test_calibrate_cli.cpp LIBS headtrack::stages LABELS unit)

# OpenCV users' calibrations: OpenCV's own samples (stereo_calib, stereo_match) and chessboard pairs, as
# Debian's opencv-doc ships them (scripts/deps installs it), built here from the installed sources. The
# test skips with a message when opencv-doc was not installed when this build was configured.
set(HEADTRACK_OPENCV_DOC /usr/share/doc/opencv-doc/examples CACHE PATH "opencv-doc's examples folder")
set(_ht_calib "")
set(_ht_match "")
if(EXISTS ${HEADTRACK_OPENCV_DOC}/cpp/stereo_calib.cpp AND EXISTS ${HEADTRACK_OPENCV_DOC}/cpp/stereo_match.cpp)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d highgui)
  foreach(sample stereo_calib stereo_match)
    add_executable(opencv_${sample} ${HEADTRACK_OPENCV_DOC}/cpp/${sample}.cpp)
    target_link_libraries(opencv_${sample} PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d
                                                   opencv_highgui)
    target_compile_options(opencv_${sample} PRIVATE -w)  # their code, not ours
  endforeach()
  set(_ht_calib $<TARGET_FILE:opencv_stereo_calib>)
  set(_ht_match $<TARGET_FILE:opencv_stereo_match>)
endif()
headtrack_add_test(test_calib_opencv SOURCES test_opencv_calib.cpp LIBS headtrack::stages LABELS integration)
target_compile_definitions(test_calib_opencv PRIVATE HEADTRACK_OPENCV_DOC="${HEADTRACK_OPENCV_DOC}"
                           OPENCV_STEREO_CALIB="${_ht_calib}" OPENCV_STEREO_MATCH="${_ht_match}")
