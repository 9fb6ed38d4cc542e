#include "io/image_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "io/frame_source.hpp"
#include "io/image_input.hpp"
#include "io/limits.hpp"
#include "io/text_input.hpp"

namespace headtrack::io::detail {

namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

void read_file_bytes(const std::filesystem::path& file, std::vector<unsigned char>& bytes) {
  read_input_bytes(file, kMaxImageFileBytes, "image file", bytes);
}

void decode_image(const std::filesystem::path& file, const std::vector<unsigned char>& bytes,
                  cv::Mat& decoded) {
  // The header is checked against the frame limits before anything is decoded; the decoder allocates
  // one image per call (the caller's buffers are still filled in place from it), so a truncated file
  // can never pass the previous frame off as this one.
  decoded.release();
  decoded = decode_image_checked(file, bytes.data(), bytes.size(), cv::IMREAD_UNCHANGED);
}

void to_gray(const std::filesystem::path& file, const cv::Mat& image, cv::Mat& out) {
  if (image.depth() != CV_8U) {
    throw InputError(file.string() + ": not an 8-bit image (depth " + std::to_string(8 * image.elemSize1()) +
                     " bits)");
  }
  switch (image.channels()) {
    case 1:
      image.copyTo(out);
      return;
    case 3:
      cv::cvtColor(image, out, cv::COLOR_BGR2GRAY);
      return;
    case 4:
      cv::cvtColor(image, out, cv::COLOR_BGRA2GRAY);
      return;
    default:
      throw InputError(file.string() + ": unsupported image with " + std::to_string(image.channels()) +
                       " channels");
  }
}

void write_file_bytes(const std::filesystem::path& file, const std::vector<unsigned char>& bytes) {
  File f(std::fopen(file.c_str(), "wb"));
  if (!f) throw InputError(file.string() + ": cannot write: " + std::strerror(errno));
  if (std::fwrite(bytes.data(), 1, bytes.size(), f.get()) != bytes.size()) {
    throw InputError(file.string() + ": cannot write: " + std::strerror(errno));
  }
  if (std::fclose(f.release()) != 0)
    throw InputError(file.string() + ": cannot write: " + std::strerror(errno));
}

std::string size_text(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

}  // namespace headtrack::io::detail
