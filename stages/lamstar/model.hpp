// A trained LAMSTAR detector of one camera (thesis 6.9: "the user may opt to save the internal training
// parameters under a filename"): the face window size it was trained on in the camera's images, the
// internal window and its strips, the network (modules and C-links). Its training from face windows and
// background images, and the model file.
//
// Scale (6.9): a face window of w x h pixels of an image is the internal W x H window (64 x 85) of the
// same image resized by (W / w, H / h) with cv::resize INTER_LINEAR (a reduction when the face is larger
// than the internal window, an enlargement when it is smaller). Training windows and detection windows
// are taken from images resized the same way, so both see the same sampling of a face. Window centres
// are in the image's own pixels (as the tracker's windows: the w x h window of centre c has its top-left
// pixel at c - (w/2, h/2)).
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "headtrack/kernels/kernels.hpp"
#include "lamstar/layout.hpp"
#include "lamstar/network.hpp"

namespace headtrack::lamstar {

class Model {
 public:
  // An untrained model for face windows of `face` pixels (w, h >= 8).
  Model(cv::Size face, const LamstarParams& params);
  Model(Model&&) noexcept = default;
  Model& operator=(Model&&) noexcept = default;
  Model(const Model& other);  // a deep copy (its network refers to the copy's layout)
  Model& operator=(const Model& other);

  cv::Size face() const { return face_; }
  const LamstarParams& params() const { return network_->params(); }
  const WindowLayout& layout() const { return *layout_; }
  const Network& network() const { return *network_; }
  Network& network() { return *network_; }

  // The size an image of `image` pixels is resized to, and the internal window's top-left pixel there
  // for the face window of centre `centre` (clamped inside the resized image).
  cv::Size scaled_size(cv::Size image) const;
  cv::Point top_left(cv::Point centre, cv::Size image) const;
  // The centres whose w x h window lies inside an image of `image` pixels (empty when it is smaller).
  cv::Rect centres(cv::Size image) const;
  void resize(const cv::Mat& image, cv::Mat& scaled) const;

 private:
  cv::Size face_;
  std::unique_ptr<WindowLayout> layout_;
  std::unique_ptr<Network> network_;
};

// What a training did, for the command's report and the tests.
struct TrainingReport {
  size_t faces = 0, backgrounds = 0;  // patterns stored
  std::array<size_t, kStrips> neurons{}, overflows{};
  // Margins on the training patterns themselves after training: the faces' median and minimum, the
  // background windows' median and maximum; and how many of each the network classifies wrongly.
  double face_margin_median = 0, face_margin_min = 0, background_margin_median = 0, background_margin_max = 0;
  size_t faces_missed = 0, backgrounds_taken = 0;
  double threshold = 0;  // the model's threshold after training
  double seconds = 0;
};

class Trainer {
 public:
  Trainer(cv::Size face, const LamstarParams& params, const kernels::Table& kernels = kernels::active());

  // One face window of `image` (CV_8UC1) at `centre` (a valid centre of the image).
  void add_face(const cv::Mat& image, cv::Point centre);
  // Every window of a background image (no face in it) on the detector's grid (every w/10, h/10) at
  // `levels` sizes (the image and its reductions by 1.2), as non-face patterns (6.9's background
  // training). Returns the windows added.
  size_t add_background(const cv::Mat& image, int levels = 3);

  size_t faces() const { return faces_.size() / pixels_; }
  size_t backgrounds() const { return backgrounds_.size() / pixels_; }

  // Storage (faces, then the background, each in an order drawn from params.seed), then the C-links.
  // std::invalid_argument without faces or without background windows.
  Model train(TrainingReport* report = nullptr) const;

 private:
  void gather_at(const cv::Mat& scaled, cv::Point top_left, std::vector<uint8_t>& into);

  Model shape_;  // its layout and scale; the network is trained in train()
  const kernels::Table* kernels_;
  size_t pixels_;
  std::vector<uint8_t> faces_, backgrounds_;  // gathered windows, pixels_ bytes each
  cv::Mat scaled_;
};

// The model file: a little-endian binary file (magic "HTLAMSTR", a version, the face size, the
// parameters, the strips, each module's neurons and links, the pair links) ending in a 64-bit FNV-1a
// checksum of everything before it. Written to a temporary name and renamed into place.
void save_model(const std::filesystem::path& file, const Model& model);
// Throws io::InputError naming the file: missing, unreadable, not a model (magic), another version,
// truncated, a checksum that does not match, sizes out of range or inconsistent with the strips.
Model load_model(const std::filesystem::path& file);

}  // namespace headtrack::lamstar
