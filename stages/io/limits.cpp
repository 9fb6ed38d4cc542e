#include "io/limits.hpp"

#include <fmt/format.h>

#include "io/frame_source.hpp"

namespace headtrack::io {
namespace {

InputLimits& limits() {
  static InputLimits value;
  return value;
}

}  // namespace

const InputLimits& input_limits() {
  return limits();
}

void set_input_limits(const InputLimits& l) {
  limits() = l;
}

void check_frame_size(int64_t width, int64_t height, const std::string& what) {
  const InputLimits& l = limits();
  if (width <= 0 || height <= 0)
    throw InputError(fmt::format("{}: frame size {}x{} is not a positive size", what, width, height));
  if (width > l.max_frame_side || height > l.max_frame_side) {
    throw InputError(fmt::format("{}: frame size {}x{} is larger than {} pixels a side (--max-frame-side)",
                                 what, width, height, l.max_frame_side));
  }
  // Both sides are at most 2^31 here, so the product fits.
  if (width * height > l.max_frame_pixels) {
    throw InputError(fmt::format("{}: frame size {}x{} has more than {} pixels (--max-frame-pixels)", what,
                                 width, height, l.max_frame_pixels));
  }
}

void check_frame_size(cv::Size size, const std::string& what) {
  check_frame_size(size.width, size.height, what);
}

}  // namespace headtrack::io
