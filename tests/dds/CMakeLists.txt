# Poses on DDS (engine/output/dds_output.hpp) read back with Cyclone DDS's C API over loopback
# (cyclonedds-loopback.xml), headtrack fuse on two simulated rigs, calibrate room on a synthetic board.
set(_dds_test_defs HEADTRACK_DDS_LOOPBACK_XML="${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-loopback.xml")
headtrack_add_test(test_dds_track SOURCES test_dds_track.cpp
                   LIBS headtrack::engine headtrack_dds_types GTest::gmock opencv_imgcodecs opencv_imgproc opencv_calib3d
                   LABELS integration)
target_compile_definitions(test_dds_track PRIVATE ${_dds_test_defs})
headtrack_add_test(test_fuse SOURCES test_fuse.cpp
                   LIBS headtrack::engine headtrack_dds_types GTest::gmock opencv_imgcodecs opencv_imgproc opencv_calib3d
                   LABELS integration)
target_compile_definitions(test_fuse PRIVATE ${_dds_test_defs})
