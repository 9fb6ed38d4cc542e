# Pipeline stages: plain classes, no threads, no locks, no TBB (camera backends excepted; tests/arch
# checks it). One library per folder (headtrack_stage() in cmake/HeadtrackBuild.cmake) with the other
# stages it uses declared, in dependency order: a folder may use only those above it.
find_package(fmt REQUIRED)

set(_stage_dirs
  base        # the shared vocabulary (Side, Mode), real-time scheduling
  io          # file sources, recordings, atomic files
  capture     # the live-source interface, backend registry, pairing, regions; backends in capture/NAME
  input       # every input by spelling: io's files and the camera backends
  calib       # stereo calibration
  rectify
  shading
  pyramid
  smoothing
  prediction
  stereo
  net         # SOM banks
  scan        # the recognition scan, the detector/tracker window searches, the background test
  lamstar     # the modified LAMSTAR face detector of thesis chapter 6
  peers       # OpenCV's Haar and LBP cascades and YuNet behind one face-detector interface
  train       # the training collector and the elliptical head tracker
  track       # the tracker, rig, front end, profile, training driver
  eval        # the thesis's measures against the simulator's truth
  sim         # the stereo rig simulator
  trials      # recognition on the simulator's hard scenes: against the exhaustive scan, the thesis protocol
  room)       # several rigs in one room: their placements, the fusion of their poses
foreach(dir IN LISTS _stage_dirs)
  add_subdirectory(${dir})
endforeach()

# Every stage, for the programs and tests that use the whole tracker.
add_library(headtrack_stages INTERFACE)
get_property(_names GLOBAL PROPERTY HEADTRACK_STAGE_NAMES)
foreach(n IN LISTS _names)
  if(NOT n MATCHES "^capture_")  # backends come whole through headtrack_input
    target_link_libraries(headtrack_stages INTERFACE headtrack_${n})
  endif()
endforeach()
add_library(headtrack::stages ALIAS headtrack_stages)
headtrack_write_stage_deps(${PROJECT_BINARY_DIR}/architecture/stage_deps.txt)
