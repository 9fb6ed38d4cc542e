#include "net/som_update.hpp"

#include "headtrack/kernels/kernels.hpp"

namespace headtrack::net {

uint32_t som_update(float* w, const uint8_t* x, float rate, size_t len, uint8_t* bytes,
                    kernels::CpuLevel level) {
  // The variants live with the other SIMD kernels (kernels/src/*.cpp, each ISA file with its own flags).
  return kernels::table_for(level).som_update(w, x, rate, len, bytes);
}

}  // namespace headtrack::net
