// images:LEFT,RIGHT: two folders of images sorted by name, or two printf-style patterns.
#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <string>
#include <vector>

#include "io/image_file.hpp"
#include "io/sources.hpp"

namespace headtrack::io::detail {

namespace fs = std::filesystem;

namespace {

bool is_image_file(const fs::path& p) {
  static constexpr std::array<const char*, 10> kExtensions = {".png", ".pgm",  ".ppm", ".pnm",  ".bmp",
                                                              ".jpg", ".jpeg", ".tif", ".tiff", ".webp"};
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return std::find(kExtensions.begin(), kExtensions.end(), ext) != kExtensions.end();
}

// A pattern with exactly one integer conversion (%d, %i, %u with an optional 0 flag and width), "%%"
// for a literal percent. Expanded here rather than handed to printf so a bad pattern cannot be UB.
class Pattern {
 public:
  explicit Pattern(const std::string& text) : text_(text) {
    bool seen = false;
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] != '%') {
        (seen ? suffix_ : prefix_) += text[i];
        continue;
      }
      if (i + 1 < text.size() && text[i + 1] == '%') {
        (seen ? suffix_ : prefix_) += '%';
        ++i;
        continue;
      }
      if (seen) throw InputError("image pattern '" + text + "': more than one % conversion");
      size_t j = i + 1;
      if (j < text.size() && text[j] == '0') {
        zero_pad_ = true;
        ++j;
      }
      while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) {
        width_ = width_ * 10 + (text[j] - '0');
        ++j;
        if (width_ > 32) throw InputError("image pattern '" + text + "': field width too large");
      }
      if (j >= text.size() || (text[j] != 'd' && text[j] != 'i' && text[j] != 'u')) {
        throw InputError("image pattern '" + text + "': expected an integer conversion such as %04d");
      }
      seen = true;
      i = j;
    }
    if (!seen) throw InputError("image pattern '" + text + "': no % conversion");
  }

  fs::path expand(int64_t index) const {
    std::string number = std::to_string(index);
    if (static_cast<int>(number.size()) < width_) {
      number.insert(0, static_cast<size_t>(width_) - number.size(), zero_pad_ ? '0' : ' ');
    }
    return prefix_ + number + suffix_;
  }

 private:
  std::string text_, prefix_, suffix_;
  bool zero_pad_ = false;
  int width_ = 0;
};

// The files of one side, in order.
std::vector<fs::path> list_images(const std::string& spec) {
  std::error_code ec;
  std::vector<fs::path> files;
  if (fs::is_directory(spec, ec)) {
    for (const auto& entry : fs::directory_iterator(spec, ec)) {
      if (entry.is_regular_file(ec) && is_image_file(entry.path())) files.push_back(entry.path());
    }
    if (ec) throw InputError(spec + ": cannot list the folder: " + ec.message());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw InputError(spec + ": no image files in the folder");
    return files;
  }
  if (spec.find('%') == std::string::npos) {
    throw InputError(spec +
                     ": no such folder (images: takes two folders, or two patterns such as left_%04d.png)");
  }
  const Pattern pattern(spec);
  int64_t first = 0;
  if (!fs::is_regular_file(pattern.expand(0), ec)) first = 1;
  for (int64_t i = first; fs::is_regular_file(pattern.expand(i), ec); ++i) files.push_back(pattern.expand(i));
  if (files.empty()) {
    throw InputError(spec + ": no file matches the pattern (looked for " + pattern.expand(0).string() +
                     " and " + pattern.expand(1).string() + ")");
  }
  return files;
}

class ImagePairSource final : public FrameSource {
 public:
  ImagePairSource(std::string left, std::string right, double fps)
      : left_spec_(std::move(left)),
        right_spec_(std::move(right)),
        left_files_(list_images(left_spec_)),
        right_files_(list_images(right_spec_)),
        fps_(fps > 0 ? fps : kDefaultImageFps) {
    if (left_files_.size() != right_files_.size()) {
      throw InputError("image counts differ: " + left_spec_ + " has " + std::to_string(left_files_.size()) +
                       ", " + right_spec_ + " has " + std::to_string(right_files_.size()));
    }
    // The size comes from the first pair; every later frame is checked against it.
    const cv::Size left_size = decoded_size(left_files_[0]);
    const cv::Size right_size = decoded_size(right_files_[0]);
    if (left_size != right_size) {
      throw InputError("image sizes differ: " + left_files_[0].string() + " is " + size_text(left_size) +
                       ", " + right_files_[0].string() + " is " + size_text(right_size));
    }
    size_ = left_size;
  }

  cv::Size size() const override { return size_; }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return static_cast<int64_t>(left_files_.size()); }
  std::string describe() const override { return "images:" + left_spec_ + "," + right_spec_; }

  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override {
    if (index_ >= left_files_.size()) return false;
    read_gray(left_files_[index_], left);
    read_gray(right_files_[index_], right);
    info.frame_id = static_cast<int64_t>(index_);
    info.left_timestamp_ns = info.right_timestamp_ns = std::llround(static_cast<double>(index_) * 1e9 / fps_);
    ++index_;
    return true;
  }

 private:
  cv::Size decoded_size(const fs::path& file) {
    read_file_bytes(file, bytes_);
    decode_image(file, bytes_, decoded_);
    return decoded_.size();
  }

  void read_gray(const fs::path& file, cv::Mat& out) {
    const cv::Size s = decoded_size(file);
    if (s != size_) {
      throw InputError(file.string() + ": image is " + size_text(s) + ", the sequence's first images are " +
                       size_text(size_));
    }
    to_gray(file, decoded_, out);
  }

  std::string left_spec_, right_spec_;
  std::vector<fs::path> left_files_, right_files_;
  double fps_;
  cv::Size size_;
  size_t index_ = 0;
  std::vector<unsigned char> bytes_;
  cv::Mat decoded_;
};

}  // namespace

std::unique_ptr<FrameSource> open_image_pair(const std::string& left, const std::string& right, double fps) {
  return std::make_unique<ImagePairSource>(left, right, fps);
}

}  // namespace headtrack::io::detail
