// Banks as lossless images a person can look at (thesis 5.2.2 step 6 saved them as AVI): a PNG grid of
// the w x h faces, 16 to a row (fewer when the bank is smaller), in bank order, left to right and top
// to bottom; the pixels outside each face's ellipse, and the tiles past the last face, are drawn in
// kOutsideGray. Loading checks the layout, so a file of another face size or count is refused.
#pragma once

#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>

#include "net/som_bank.hpp"

namespace headtrack::net {

inline constexpr uint8_t kOutsideGray = 128;
inline constexpr int kBankImageColumns = 16;

// The grid image of a bank (CV_8UC1).
cv::Mat bank_grid(const SomBank& bank);

// Writes the grid as PNG: to a temporary name beside `file`, then renamed over it, so a failure never
// leaves a half-written or half-overwritten file. Throws io::InputError naming the file on failure,
// std::invalid_argument for an empty bank.
void save_bank_image(const std::filesystem::path& file, const SomBank& bank);

// Reads a bank saved by save_bank_image, bit-exact. Throws io::InputError naming the file when it is
// missing, unreadable, not 8-bit grayscale, not the grid of `count` faces of w x h, or has anything but
// kOutsideGray outside the ellipses.
SomBank load_bank_image(const std::filesystem::path& file, int w, int h, size_t count);

}  // namespace headtrack::net
