# The direction of dependencies of DESIGN.md, checked on the sources:
#  - stages/ never includes oneTBB, nor Aravis (stages/capture/aravis/ excepted), nor engine/ headers;
#  - oneTBB flow-graph headers and graph wiring (make_edge) appear only under engine/flow/;
#  - Aravis is included only under stages/capture/aravis/;
#  - kernels/ depends on nothing but the standard library;
#  - SIMD (intrinsics headers, target attributes or pragmas) lives only in kernels/src/ and bench/'s
#    ceiling files, each ISA in its own file compiled with its own flags and dispatched at run time;
#  - oneTBB is included only under engine/flow/ (it is PRIVATE to that library);
#  - engine's folders in order: core/ uses neither output/ nor flow/, output/ does not use flow/;
#  - stages/ has no threads and no locks, camera backends (stages/capture/NAME/) excepted;
#  - a stage includes only its own headers and those of the stages it declares (headtrack_stage(... STAGES
#    ...), transitively), and the declared dependencies have no cycle (STAGE_DEPS: the file the build
#    writes, "NAME: DEP DEP ...", NAME the folder below stages/ with '/' as '_').
# Usage: cmake -DROOT=<source tree> [-DSTAGE_DEPS=<file>] -P check_architecture.cmake
#        (fails listing every violation)
cmake_minimum_required(VERSION 3.25)
if(NOT ROOT)
  message(FATAL_ERROR "ROOT is not set")
endif()

set(violations "")

# The declared stage dependencies, closed transitively; a stage reachable from itself is a cycle.
set(stages "")
if(STAGE_DEPS)
  file(STRINGS ${STAGE_DEPS} dep_lines)
  foreach(l IN LISTS dep_lines)
    string(REGEX MATCH "^([a-z0-9_]+):(.*)$" m "${l}")
    set(n "${CMAKE_MATCH_1}")
    string(STRIP "${CMAKE_MATCH_2}" d)
    separate_arguments(d)
    list(APPEND stages ${n})
    set(direct_${n} ${d})
  endforeach()
  foreach(n IN LISTS stages)
    set(reach ${direct_${n}})
    set(todo ${direct_${n}})
    while(todo)
      list(POP_FRONT todo x)
      foreach(y IN LISTS direct_${x})
        if(NOT y IN_LIST reach)
          list(APPEND reach ${y})
          list(APPEND todo ${y})
        endif()
      endforeach()
    endwhile()
    set(reach_${n} ${reach})
    if(n IN_LIST reach)
      list(APPEND violations "stage ${n}: its declared dependencies lead back to it (a cycle)")
    endif()
  endforeach()
endif()

# The stage a path below stages/ (a file, or a header as included) belongs to: capture/aravis/x.hpp is
# capture_aravis when that stage exists, else the first folder.
function(stage_of path out)
  set(r "")
  string(REGEX MATCH "^([a-z0-9_]+)/([a-z0-9_]+)/" two "${path}")
  if(two AND "${CMAKE_MATCH_1}_${CMAKE_MATCH_2}" IN_LIST stages)
    set(r "${CMAKE_MATCH_1}_${CMAKE_MATCH_2}")
  else()
    string(REGEX MATCH "^([a-z0-9_]+)/" one "${path}")
    if(one AND CMAKE_MATCH_1 IN_LIST stages)
      set(r "${CMAKE_MATCH_1}")
    endif()
  endif()
  set(${out} "${r}" PARENT_SCOPE)
endfunction()

file(GLOB_RECURSE files RELATIVE ${ROOT}
     ${ROOT}/kernels/*.cpp ${ROOT}/kernels/*.hpp ${ROOT}/kernels/*.h
     ${ROOT}/stages/*.cpp ${ROOT}/stages/*.hpp ${ROOT}/stages/*.h
     ${ROOT}/engine/*.cpp ${ROOT}/engine/*.hpp ${ROOT}/engine/*.h
     ${ROOT}/apps/*.cpp ${ROOT}/apps/*.hpp ${ROOT}/apps/*.h
     ${ROOT}/bench/*.cpp ${ROOT}/bench/*.hpp ${ROOT}/bench/*.h
     ${ROOT}/profiling/*.cpp ${ROOT}/profiling/*.hpp ${ROOT}/profiling/*.h)
list(SORT files)

foreach(f ${files})
  file(STRINGS ${ROOT}/${f} lines)
  set(n 0)
  foreach(line IN LISTS lines)
    math(EXPR n "${n} + 1")
    set(where "${f}:${n}")
    string(REGEX MATCH "^[ \t]*#[ \t]*include[ \t]*[<\"]([^>\"]+)[>\"]" inc "${line}")
    set(header "${CMAKE_MATCH_1}")
    if(inc)
      if(f MATCHES "^stages/" AND stages)
        string(REGEX REPLACE "^stages/" "" below "${f}")
        stage_of("${below}" own)
        stage_of("${header}" used)
        if(own AND used AND NOT used STREQUAL own AND NOT used IN_LIST reach_${own})
          list(APPEND violations
               "${where}: stage ${own} includes ${header} of stage ${used}, which it does not declare (STAGES)")
        endif()
      endif()
      if(f MATCHES "^engine/core/" AND header MATCHES "^engine/(output|flow|view)/")
        list(APPEND violations "${where}: engine/core uses no other engine folder (${header})")
      endif()
      if(f MATCHES "^engine/output/" AND header MATCHES "^engine/(flow|view)/")
        list(APPEND violations "${where}: engine/output does not use engine/flow or engine/view (${header})")
      endif()
      if(f MATCHES "^stages/" AND NOT f MATCHES "^stages/capture/[a-z0-9_]+/"
         AND header MATCHES "^(thread|mutex|shared_mutex|condition_variable|future|semaphore|latch|barrier|stop_token)$")
        list(APPEND violations
             "${where}: stages/ has no threads or locks (<${header}>): they belong to engine/ or a camera backend")
      endif()
      set(is_tbb FALSE)
      if(header MATCHES "^(tbb|oneapi/tbb)[/.]")
        set(is_tbb TRUE)
      endif()
      set(is_aravis FALSE)
      if(header MATCHES "^(arv[a-z]*\\.h|aravis)")
        set(is_aravis TRUE)
      endif()
      if(f MATCHES "^stages/" AND is_tbb)
        list(APPEND violations "${where}: stages/ must not include oneTBB (${header}): threads belong to engine/")
      endif()
      if(is_tbb AND header MATCHES "flow_graph" AND NOT f MATCHES "^engine/flow/")
        list(APPEND violations "${where}: the oneTBB flow graph (${header}) is included only under engine/flow/")
      elseif(is_tbb AND NOT f MATCHES "^engine/flow/|^stages/")
        list(APPEND violations "${where}: oneTBB (${header}) is included only under engine/flow/")
      endif()
      if(is_aravis AND NOT f MATCHES "^stages/capture/aravis/")
        list(APPEND violations "${where}: Aravis (${header}) is included only under stages/capture/aravis/")
      endif()
      if(f MATCHES "^stages/" AND header MATCHES "^engine/")
        list(APPEND violations "${where}: stages/ must not depend on engine/ (${header})")
      endif()
      if(f MATCHES "^kernels/" AND NOT header MATCHES "^headtrack/kernels/"
         AND header MATCHES "(/|\\.h$|\\.hpp$)" AND NOT header MATCHES "^[a-z0-9_]+intrin\\.h$|^cpuid\\.h$|^[a-z_]+\\.hpp$")
        list(APPEND violations "${where}: kernels/ depends only on the standard library (${header})")
      endif()
      if(header MATCHES "^[a-z0-9_]+intrin\\.h$" AND NOT f MATCHES "^kernels/src/|^bench/ceiling")
        list(APPEND violations "${where}: SIMD intrinsics (${header}) belong in kernels/src/, one ISA per file")
      endif()
    endif()
    if(line MATCHES "__attribute__[ \t]*\\(\\([ \t]*target|#[ \t]*pragma[ \t]+GCC[ \t]+target"
       AND NOT f MATCHES "^kernels/src/|^bench/ceiling")
      list(APPEND violations "${where}: per-function ISA targets belong in kernels/src/ (ISA files with flags)")
    endif()
    if(f MATCHES "^stages/" AND NOT f MATCHES "^stages/capture/[a-z0-9_]+/"
       AND line MATCHES "std::(j?thread|async|mutex|shared_mutex|recursive_mutex|condition_variable)[^_a-z]|pthread_(create|mutex_|cond_)")
      list(APPEND violations
           "${where}: stages/ has no threads or locks: they belong to engine/ or a camera backend")
    endif()
    if(line MATCHES "make_edge" AND NOT f MATCHES "^engine/flow/")
      list(APPEND violations "${where}: graph wiring (make_edge) lives only in engine/flow/")
    endif()
  endforeach()
endforeach()

list(LENGTH files count)
if(violations)
  list(LENGTH violations nv)
  string(REPLACE ";" "\n  " text "${violations}")
  message(FATAL_ERROR "architecture: ${nv} violation(s) in ${count} files:\n  ${text}")
endif()
message(STATUS "architecture: ${count} files follow the direction of dependencies")
