#include "net/bank_image.hpp"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/image_input.hpp"

namespace headtrack::net {

namespace {

struct Layout {
  int columns;
  int rows;
};

Layout layout_for(size_t count) {
  const auto n = static_cast<int>(count);
  const int columns = n < kBankImageColumns ? n : kBankImageColumns;
  return {columns, (n + columns - 1) / columns};
}

// Mask of the ellipse in one w x h tile: 1 inside, 0 outside.
cv::Mat ellipse_mask(const SomBank& bank) {
  cv::Mat mask(bank.height(), bank.width(), CV_8UC1, cv::Scalar(0));
  for (const kernels::Span& s : bank.spans()) mask(cv::Rect(s.x, s.y, s.len, 1)).setTo(1);
  return mask;
}

std::string quoted(const std::filesystem::path& file) {
  std::string q(1, '\'');
  q += file.string();
  q += '\'';
  return q;
}

}  // namespace

cv::Mat bank_grid(const SomBank& bank) {
  if (bank.empty()) throw std::invalid_argument("bank image: the bank is empty");
  const Layout l = layout_for(bank.count());
  const int w = bank.width();
  const int h = bank.height();
  cv::Mat grid(l.rows * h, l.columns * w, CV_8UC1, cv::Scalar(kOutsideGray));
  for (size_t i = 0; i < bank.count(); ++i) {
    const int tx = static_cast<int>(i) % l.columns * w;
    const int ty = static_cast<int>(i) / l.columns * h;
    const uint8_t* v = bank.vector(i);
    for (const kernels::Span& s : bank.spans()) {
      uint8_t* row = grid.ptr(ty + s.y) + tx + s.x;
      for (int j = 0; j < s.len; ++j) row[j] = *v++;
    }
  }
  return grid;
}

void save_bank_image(const std::filesystem::path& file, const SomBank& bank) {
  const cv::Mat grid = bank_grid(bank);
  std::vector<uchar> png;
  if (!cv::imencode(".png", grid, png)) throw io::InputError("cannot encode the bank image " + quoted(file));
  try {
    io::write_file_atomically(file, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  } catch (const std::exception& e) {
    throw io::InputError("cannot write the bank image " + quoted(file) + ": " + e.what());
  }
}

SomBank load_bank_image(const std::filesystem::path& file, int w, int h, size_t count) {
  if (count == 0) throw std::invalid_argument("bank image: a bank needs at least one vector");
  const cv::Mat img = io::read_image(file, cv::IMREAD_UNCHANGED, "bank image");
  if (img.type() != CV_8UC1) {
    throw io::InputError("bank image " + quoted(file) + " is not an 8-bit grayscale image");
  }
  SomBank bank(w, h, count);
  const Layout l = layout_for(count);
  if (img.cols != l.columns * w || img.rows != l.rows * h) {
    throw io::InputError("bank image " + quoted(file) + " is " + std::to_string(img.cols) + "x" +
                         std::to_string(img.rows) + ", not the grid of " + std::to_string(count) +
                         " faces of " + std::to_string(w) + "x" + std::to_string(h) + " (" +
                         std::to_string(l.columns * w) + "x" + std::to_string(l.rows * h) + ")");
  }
  const cv::Mat mask = ellipse_mask(bank);
  std::vector<uint8_t> v(bank.length());
  const size_t tiles = static_cast<size_t>(l.columns) * static_cast<size_t>(l.rows);
  for (size_t i = 0; i < tiles; ++i) {
    const int tx = static_cast<int>(i) % l.columns * w;
    const int ty = static_cast<int>(i) / l.columns * h;
    const bool used = i < count;
    size_t k = 0;
    for (int y = 0; y < h; ++y) {
      const uint8_t* row = img.ptr(ty + y) + tx;
      const uint8_t* m = mask.ptr(y);
      for (int x = 0; x < w; ++x) {
        if (used && m[x] != 0) {
          v[k++] = row[x];
        } else if (row[x] != kOutsideGray) {
          throw io::InputError("bank image " + quoted(file) + " is not a bank of " + std::to_string(w) + "x" +
                               std::to_string(h) + " faces: pixel (" + std::to_string(tx + x) + ", " +
                               std::to_string(ty + y) + ") outside the faces' ellipses is not gray");
        }
      }
    }
    if (used) bank.push_back(v.data());
  }
  return bank;
}

}  // namespace headtrack::net
