# Build helpers shared by every folder: warnings, sanitizers, ISA flags, check targets.

add_library(headtrack_warnings INTERFACE)
# -Wno-restrict: GCC 12 warns falsely on std::string operator+ at -O3 (GCC bug 105329).
target_compile_options(headtrack_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>
                                                    -Wno-sign-conversion)

if(HEADTRACK_SANITIZE STREQUAL "address")
  set(_ht_san -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
elseif(HEADTRACK_SANITIZE STREQUAL "thread")
  set(_ht_san -fsanitize=thread -fno-omit-frame-pointer)
elseif(HEADTRACK_SANITIZE STREQUAL "fuzzer")
  # clang only: ASan + UBSan with libFuzzer's coverage in every object; the fuzz targets (tests/fuzz) link
  # libFuzzer's main.
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HEADTRACK_SANITIZE=fuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  set(_ht_san -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
elseif(NOT HEADTRACK_SANITIZE STREQUAL "")
  message(FATAL_ERROR "HEADTRACK_SANITIZE must be empty, 'address', 'thread' or 'fuzzer', not '${HEADTRACK_SANITIZE}'")
endif()
if(_ht_san)
  add_compile_options(${_ht_san})
  add_link_options(${_ht_san})
endif()

# Compile one source file for an instruction-set level; nothing else gets these flags.
function(headtrack_isa_source file level)
  if(level STREQUAL "avx2")
    set_source_files_properties(${file} PROPERTIES COMPILE_OPTIONS "-mavx2")
  elseif(level STREQUAL "avx512")
    set_source_files_properties(${file} PROPERTIES COMPILE_OPTIONS "-mavx512f;-mavx512bw;-mavx512vl;-mavx2;-Wno-uninitialized;-Wno-maybe-uninitialized")
    # (GCC 12 warns inside its own avx512 headers about _mm512_undefined_*; not about our code.)
  elseif(NOT level STREQUAL "sse2")
    message(FATAL_ERROR "unknown ISA level ${level}")
  endif()
endfunction()

function(headtrack_add_check_targets)
  find_program(CLANG_FORMAT clang-format)
  find_program(CLANG_TIDY clang-tidy)
  file(GLOB_RECURSE _ht_sources CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/kernels/*.cpp ${PROJECT_SOURCE_DIR}/kernels/*.hpp
       ${PROJECT_SOURCE_DIR}/stages/*.cpp ${PROJECT_SOURCE_DIR}/stages/*.hpp
       ${PROJECT_SOURCE_DIR}/engine/*.cpp ${PROJECT_SOURCE_DIR}/engine/*.hpp
       ${PROJECT_SOURCE_DIR}/apps/*.cpp ${PROJECT_SOURCE_DIR}/apps/*.hpp
       ${PROJECT_SOURCE_DIR}/bench/*.cpp ${PROJECT_SOURCE_DIR}/bench/*.hpp
       ${PROJECT_SOURCE_DIR}/profiling/*.cpp ${PROJECT_SOURCE_DIR}/profiling/*.hpp
       ${PROJECT_SOURCE_DIR}/tests/*.cpp ${PROJECT_SOURCE_DIR}/tests/*.hpp)
  list(FILTER _ht_sources EXCLUDE REGEX "/tests/arch/fixtures/")
  if(CLANG_FORMAT)
    add_custom_target(check-format COMMAND ${CLANG_FORMAT} --dry-run --Werror ${_ht_sources}
                      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} COMMENT "clang-format --dry-run")
    add_custom_target(format COMMAND ${CLANG_FORMAT} -i ${_ht_sources} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  endif()
  if(CLANG_TIDY)
    set(_ht_tidy_sources ${_ht_sources})
    list(FILTER _ht_tidy_sources INCLUDE REGEX "\\.cpp$")
    add_custom_target(check-tidy COMMAND ${CLANG_TIDY} -p ${PROJECT_BINARY_DIR} --quiet ${_ht_tidy_sources}
                      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} COMMENT "clang-tidy")
  endif()
endfunction()

# One library per stages folder: headtrack_stage(NAME SOURCES ... [STAGES dep ...] [LIBS ...]
# [PRIVATE_LIBS ...]). STAGES are the other stages folders it uses (their targets, PUBLIC: a stage's
# headers may name their types); tests/arch checks every include of a stages header against them, so
# an include that the declared dependencies do not allow, or a cycle, fails the architecture test.
# NAME is the folder's path below stages/ with '/' as '_' (capture/aravis -> capture_aravis).
function(headtrack_stage name)
  cmake_parse_arguments(S "" "" "SOURCES;STAGES;LIBS;PRIVATE_LIBS" ${ARGN})
  add_library(headtrack_${name} STATIC ${S_SOURCES})
  target_include_directories(headtrack_${name} PUBLIC ${PROJECT_SOURCE_DIR}/stages)
  set(_deps "")
  foreach(s IN LISTS S_STAGES)
    list(APPEND _deps headtrack_${s})
  endforeach()
  target_link_libraries(headtrack_${name} PUBLIC ${_deps} ${S_LIBS} PRIVATE ${S_PRIVATE_LIBS} headtrack_warnings)
  add_library(headtrack::${name} ALIAS headtrack_${name})
  set_property(GLOBAL APPEND PROPERTY HEADTRACK_STAGE_NAMES ${name})
  set_property(GLOBAL PROPERTY HEADTRACK_STAGE_DEPS_${name} "${S_STAGES}")
endfunction()

# The declared dependencies of every stage, for tests/arch: writes FILE with one line per stage,
# "NAME: DEP DEP ...".
function(headtrack_write_stage_deps file)
  get_property(_names GLOBAL PROPERTY HEADTRACK_STAGE_NAMES)
  set(_text "")
  foreach(n IN LISTS _names)
    get_property(_d GLOBAL PROPERTY HEADTRACK_STAGE_DEPS_${n})
    string(REPLACE ";" " " _d "${_d}")
    string(APPEND _text "${n}: ${_d}\n")
  endforeach()
  file(WRITE ${file} "${_text}")
endfunction()
