target_sources(headtrack_stages PRIVATE som_bank.cpp training.cpp bank_image.cpp som_update.cpp)
# som_update.hpp: every variant must round like the scalar reference, so no fused multiply-adds. (GCC 12
# warns inside its own avx512 headers about _mm512_undefined_*, as for the kernels; not about our code.)
set_source_files_properties(som_update.cpp DIRECTORY ${PROJECT_SOURCE_DIR}/stages PROPERTIES COMPILE_OPTIONS
                            "-ffp-contract=off;-Wno-uninitialized;-Wno-maybe-uninitialized")
