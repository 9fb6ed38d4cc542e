# Live capture: the live-source interface, the backend registry, the camera-independent logic (spec,
# options, pairing, regions of interest). Camera backends live in subfolders (capture/NAME/), each a
# library of its own registered with headtrack_camera_backend(); they are the only code in stages/
# that may own threads and locks (tests/arch), and capture/aravis/ the only code that includes Aravis.
headtrack_stage(capture SOURCES backend.cpp capture_types.cpp roi_planner.cpp timestamp_pairer.cpp STAGES base io)

# headtrack_camera_backend(NAME SOURCES ... LIBS ...): a stage capture_NAME that stages/input links whole.
function(headtrack_camera_backend name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  headtrack_stage(capture_${name} SOURCES ${B_SOURCES} STAGES base io capture LIBS ${B_LIBS})
  set_property(GLOBAL APPEND PROPERTY HEADTRACK_CAMERA_BACKENDS capture_${name})
endfunction()

if(HEADTRACK_WITH_ARAVIS)
  add_subdirectory(aravis)
endif()
