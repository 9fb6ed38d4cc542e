add_library(headtrack_kernels
  src/cpu.cpp
  src/dispatch.cpp
  src/ellipse.cpp
  src/ref.cpp
  src/sse2.cpp
  src/avx2.cpp
  src/avx512.cpp
  src/dot_ref.cpp
  src/dot_sse2.cpp
  src/dot_avx2.cpp
  src/dot_avx512.cpp)
# The reference stays scalar: without auto-vectorization it is the baseline SIMD is measured against.
set_source_files_properties(src/ref.cpp src/dot_ref.cpp PROPERTIES COMPILE_OPTIONS "-fno-tree-vectorize")
headtrack_isa_source(src/avx2.cpp avx2)
headtrack_isa_source(src/avx512.cpp avx512)
headtrack_isa_source(src/dot_avx2.cpp avx2)
headtrack_isa_source(src/dot_avx512.cpp avx512)
target_include_directories(headtrack_kernels PUBLIC include PRIVATE src)
# No fused multiply-adds anywhere in the kernels: the float kernels (som_update) give the reference's
# bits at every level.
target_compile_options(headtrack_kernels PRIVATE -ffp-contract=off)
target_link_libraries(headtrack_kernels PRIVATE headtrack_warnings)
add_library(headtrack::kernels ALIAS headtrack_kernels)
