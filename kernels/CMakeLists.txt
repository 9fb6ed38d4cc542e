add_library(headtrack_kernels
  src/cpu.cpp
  src/dispatch.cpp
  src/ellipse.cpp
  src/ref.cpp
  src/sse2.cpp
  src/avx2.cpp
  src/avx512.cpp)
headtrack_isa_source(src/avx2.cpp avx2)
headtrack_isa_source(src/avx512.cpp avx512)
target_include_directories(headtrack_kernels PUBLIC include PRIVATE src)
target_link_libraries(headtrack_kernels PRIVATE headtrack_warnings)
add_library(headtrack::kernels ALIAS headtrack_kernels)
