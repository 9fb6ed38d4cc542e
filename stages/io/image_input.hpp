// Reading an image file within limits (io/limits.hpp): the file is a regular file of at most
// kMaxImageFileBytes; its header is read before anything is decoded, and an image whose width, height or
// pixel count is beyond the frame limits is refused before the decoder allocates it (a 1 MB PNG can
// claim 32768x32768). Only the formats headtrack uses are decoded: PNG, JPEG, BMP, PNM (PGM, PPM, PAM),
// TIFF and WebP; anything else OpenCV could decode (Sun raster, HDR, PFM, ...) is refused.
#pragma once

#include <cstddef>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace headtrack::io {

struct ImageHeader {
  std::string format;  // "PNG", "JPEG", "BMP", "PNM", "TIFF", "WebP"
  cv::Size size;
  // Binary PGM and PPM (P5, P6): the bytes the file must have at least, its header and its pixels (a
  // shorter file is refused before the decoder sees it); 0 for the other formats.
  std::size_t min_bytes = 0;
};

// What the bytes' header says, or an error text saying why they are not an image headtrack reads.
struct ProbeResult {
  std::optional<ImageHeader> header;
  std::string error;
};
ProbeResult probe_image(const unsigned char* data, std::size_t size);

// Decodes `bytes` (named `file` in messages) after probe_image and check_frame_size; `flags` as
// cv::imdecode's (IMREAD_UNCHANGED, IMREAD_GRAYSCALE). Throws InputError naming the file.
cv::Mat decode_image_checked(const std::filesystem::path& file, const unsigned char* data, std::size_t size,
                             int flags);

// Reads and decodes `file`; `what` names the kind of image ("bank image", "label map") in messages.
cv::Mat read_image(const std::filesystem::path& file, int flags, const std::string& what);

}  // namespace headtrack::io
