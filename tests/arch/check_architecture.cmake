# The direction of dependencies of DESIGN.md, checked on the sources:
#  - stages/ never includes oneTBB, nor Aravis (stages/capture/aravis/ excepted), nor engine/ headers;
#  - oneTBB flow-graph headers and graph wiring (make_edge) appear only under engine/flow/;
#  - Aravis is included only under stages/capture/aravis/;
#  - kernels/ depends on nothing but the standard library;
#  - SIMD (intrinsics headers, target attributes or pragmas) lives only in kernels/src/ and bench/'s
#    ceiling files, each ISA in its own file compiled with its own flags and dispatched at run time.
# Usage: cmake -DROOT=<source tree> -P check_architecture.cmake   (fails listing every violation)
if(NOT ROOT)
  message(FATAL_ERROR "ROOT is not set")
endif()

set(violations "")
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
