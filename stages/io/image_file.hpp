// Internal to stages/io: reading and writing one image file with buffers reused from frame to frame.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <vector>

namespace headtrack::io::detail {

// Reads the whole file into `bytes` (resized, capacity kept). Throws InputError naming the file.
void read_file_bytes(const std::filesystem::path& file, std::vector<unsigned char>& bytes);

// Decodes `bytes` (any format OpenCV reads) into `decoded` as stored (depth and channels unchanged).
// Throws InputError naming `file` if it cannot be decoded.
void decode_image(const std::filesystem::path& file, const std::vector<unsigned char>& bytes,
                  cv::Mat& decoded);

// Converts an 8-bit image of 1, 3 (BGR) or 4 (BGRA) channels to gray in `out`, written in place when
// `out` is already CV_8UC1 of that size. Throws InputError naming `file` for other depths.
void to_gray(const std::filesystem::path& file, const cv::Mat& image, cv::Mat& out);

// Writes `bytes` to `file`; throws InputError naming the file if anything fails (disk full, ...).
void write_file_bytes(const std::filesystem::path& file, const std::vector<unsigned char>& bytes);

// "320x240"
std::string size_text(cv::Size size);

}  // namespace headtrack::io::detail
