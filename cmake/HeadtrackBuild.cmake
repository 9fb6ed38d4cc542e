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
elseif(NOT HEADTRACK_SANITIZE STREQUAL "")
  message(FATAL_ERROR "HEADTRACK_SANITIZE must be empty, 'address' or 'thread', not '${HEADTRACK_SANITIZE}'")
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
