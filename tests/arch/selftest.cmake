# The architecture check must fail on a tree that breaks each rule, naming each file.
execute_process(COMMAND ${CMAKE_COMMAND} -DROOT=${FIXTURES}/bad -DSTAGE_DEPS=${FIXTURES}/bad/stage_deps.txt -P ${CHECK} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "the architecture check passed a tree with violations:\n${out}${err}")
endif()
foreach(expected "stages/track/uses_tbb.cpp:3: stages/ must not include oneTBB"
                 "stages/track/uses_tbb.cpp:4: stages/ must not depend on engine/"
                 "stages/track/uses_tbb.cpp:7: graph wiring"
                 "apps/wires_graph.cpp:3: the oneTBB flow graph"
                 "apps/wires_graph.cpp:2: Aravis"
                 "apps/wires_graph.cpp:6: graph wiring"
                 "kernels/uses_opencv.cpp:3: kernels/ depends only on the standard library"
                 "kernels/uses_opencv.cpp:2: SIMD intrinsics"
                 "stages/net/simd.cpp:2: SIMD intrinsics"
                 "stages/net/simd.cpp:4: per-function ISA targets"
                 "stages/capture/mailbox.cpp:2: stages/ has no threads or locks (<mutex>)"
                 "stages/capture/mailbox.cpp:3: stages/ has no threads or locks"
                 "stages/sim/uses_track.cpp:2: stage sim includes track/tracker.hpp of stage track"
                 "stages/sim/uses_track.cpp:4: stage sim includes capture/aravis/aravis_source.hpp of stage capture_aravis"
                 "engine/core/uses_flow.cpp:2: engine/core uses no other engine folder"
                 "bench/uses_tbb.cpp:2: oneTBB (oneapi/tbb/parallel_for.h) is included only under engine/flow/"
                 "stage loop_a: its declared dependencies lead back to it"
                 "stage loop_b: its declared dependencies lead back to it"
                 "18 violation")
  string(FIND "${err}" "${expected}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the architecture check did not report '${expected}':\n${err}")
  endif()
endforeach()
foreach(allowed "engine/flow/graph.cpp" "stages/capture/aravis/camera.cpp" "stages/sim/uses_track.cpp:3")
  string(FIND "${err}" "${allowed}" at)
  if(NOT at EQUAL -1)
    message(FATAL_ERROR "the architecture check flagged ${allowed}, which is allowed:\n${err}")
  endif()
endforeach()
message(STATUS "architecture check self-test: every planted violation reported")
