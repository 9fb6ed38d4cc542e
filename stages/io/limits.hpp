// Limits that bound the memory and time any input can make headtrack spend, checked before anything is
// allocated for it: the size of a frame (meta.yml, calib.yml, an image's header, a video's stream, the
// simulator's --size), the size of text inputs and of their lines. A frame of more than
// max_frame_side pixels a side or max_frame_pixels pixels is refused with a message naming the input and
// the global flag that raises the limit (--max-frame-side, --max-frame-pixels).
#pragma once

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>

namespace headtrack::io {

struct InputLimits {
  int max_frame_side = 8192;           // pixels, width or height
  int64_t max_frame_pixels = 1 << 23;  // 8 Mpx (3840x2160 fits): about 600 MB for `track` at that size
};

// The limits in force (process-wide; set once by the command line before anything is read).
const InputLimits& input_limits();
void set_input_limits(const InputLimits& limits);

// Throws InputError "WHAT: frame size WxH ..." when `size` is not positive or beyond the limits.
void check_frame_size(cv::Size size, const std::string& what);
// The same for a size given as two 64-bit numbers (before they are narrowed to int).
void check_frame_size(int64_t width, int64_t height, const std::string& what);

// Text inputs: YAML files (meta.yml, calib.yml, profile.yml, configs, scenes) and CSV files
// (timestamps.csv, poses, truth, latency logs, trajectories).
inline constexpr std::size_t kMaxYamlBytes = 4u << 20;   // 4 MiB
inline constexpr std::size_t kMaxCsvBytes = 1u << 30;    // 1 GiB (a latency log of hours)
inline constexpr std::size_t kMaxLineBytes = 64u << 10;  // 64 KiB
// Image files (PNG frames, bank images, faces, chessboards): the encoded bytes.
inline constexpr std::size_t kMaxImageFileBytes = 256u << 20;  // 256 MiB

}  // namespace headtrack::io
