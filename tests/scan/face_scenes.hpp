// Realistic test scenes for the scans: real faces (ORL / AT&T, 40 subjects x 10 views; LFW crops)
// pasted with a soft elliptical edge into real textured backgrounds (the Middlebury left images), at
// random sub-pixel positions, with a little gain change and sensor noise. Banks come from other views
// of the same subject, as a training recording would give them. Nothing here is copied into the
// repository: everything is read from the shared data folder.
#pragma once

#include <array>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <vector>

#include "net/som_bank.hpp"

namespace headtrack::test {

// The trained face size of these scenes: ORL's 60x80 face region at a scale of 0.6.
inline constexpr int kFaceW = 36;
inline constexpr int kFaceH = 48;
inline constexpr double kFaceScale = 0.6;

struct FaceData {
  std::vector<std::array<cv::Mat, 10>> orl;  // [subject][view], 92x112
  std::vector<cv::Mat> lfw;                  // the 100 LFW face crops, 25x25
  std::vector<cv::Mat> backgrounds;          // Middlebury im2, grayscale
};

// Reads the data from `data` (the shared data folder); nullopt when any part is missing.
std::optional<FaceData> load_face_data(const std::filesystem::path& data);

// Pastes ORL `view` so that its face centre lands at `centre` (sub-pixel), scaled by `scale`, its
// intensities times `gain`.
void paste_orl(cv::Mat& dst, const cv::Mat& view, cv::Point2d centre, double scale, double gain);
// Pastes an LFW crop (a tight face) scaled to the face size around `centre`.
void paste_lfw(cv::Mat& dst, const cv::Mat& crop, cv::Point2d centre, double gain);

// 512 face vectors of `subject` from `views` (0-based), in "recording" order: each view in turn, with
// the jitter a training recording has (+-1 px, +-3 % scale, +-5 % gain).
net::SomBank training_set(const FaceData& data, int subject, const std::vector<int>& views,
                          std::mt19937_64& rng, size_t frames = 512);

// A w x h background crop of a random background at a random place.
cv::Mat background_crop(const FaceData& data, cv::Size size, std::mt19937_64& rng);

// Adds Gaussian noise of the given sigma (grey levels), saturating.
void add_noise(cv::Mat& img, double sigma, std::mt19937_64& rng);

}  // namespace headtrack::test
