// Helpers shared by the tests of stages/io: random frames, small recordings, InputError checks.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "io/frame_source.hpp"
#include "io/recording.hpp"
#include "support/test_support.hpp"

namespace headtrack::io::test {

namespace fs = std::filesystem;

struct StereoFrames {
  std::vector<cv::Mat> left, right;
  std::vector<FrameInfo> info;
};

// Random 8-bit frames (every value 0..255 occurs), seeded from the test seed.
inline StereoFrames random_frames(int count, cv::Size size, uint64_t salt = 0) {
  std::mt19937_64 rng(headtrack::test::seed() + salt);
  std::uniform_int_distribution<int> byte(0, 255);
  StereoFrames f;
  for (int i = 0; i < count; ++i) {
    cv::Mat l(size, CV_8UC1), r(size, CV_8UC1);
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        l.at<uint8_t>(y, x) = static_cast<uint8_t>(byte(rng));
        r.at<uint8_t>(y, x) = static_cast<uint8_t>(byte(rng));
      }
    }
    f.left.push_back(l);
    f.right.push_back(r);
    // Frame ids with a gap and camera timestamps that differ between the sides, as a live capture has.
    FrameInfo info;
    info.frame_id = i < 2 ? i : i + 5;
    info.left_timestamp_ns = 1'000'000'000'000LL + i * 10'000'123LL;
    info.right_timestamp_ns = info.left_timestamp_ns + 777 + i;
    f.info.push_back(info);
  }
  return f;
}

inline void write_recording(const fs::path& dir, const StereoFrames& f, double fps = 100.0,
                            const std::string& source = "test:random", bool overwrite = false) {
  RecordingWriter writer(dir, f.left.at(0).size(), fps, source, overwrite);
  for (size_t i = 0; i < f.left.size(); ++i) writer.write(f.left[i], f.right[i], f.info[i]);
  writer.finish();
}

inline bool equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

// The message of the InputError that fn throws ("" and a test failure if it throws none).
inline std::string input_error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected io::InputError, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected io::InputError, nothing thrown";
  return {};
}

// Reads a whole source.
inline StereoFrames read_all(FrameSource& source) {
  StereoFrames f;
  cv::Mat l, r;
  FrameInfo info;
  while (source.read(l, r, info)) {
    f.left.push_back(l.clone());
    f.right.push_back(r.clone());
    f.info.push_back(info);
  }
  return f;
}

// Names in `dir`, hidden ones included (to see that no temporary folder is left behind).
inline std::vector<std::string> entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace headtrack::io::test
