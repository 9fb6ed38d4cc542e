// The page in headless Chromium (Debian's chromium) for the view's browser tests (tests/view,
// tests/capture/test_live_train): a screenshot, and where the page drew what, by its exact colours
// (engine/view/page.hpp).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>

#include "base/vocabulary.hpp"
#include "support/test_support.hpp"

namespace headtrack::test {

inline std::optional<std::string> chromium() {
  for (const char* c : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
    if (::access(c, X_OK) == 0) return std::string(c);
  return std::nullopt;
}

// The page at `url` as a 1320x760 screenshot in `file` (`profile`: the browser's own folder; `flags`:
// more of chromium's, quoted for the shell).
inline cv::Mat screenshot(const std::string& chrome, const std::string& url,
                          const std::filesystem::path& file, const std::filesystem::path& profile,
                          const std::string& flags = "") {
  std::filesystem::remove(file);
  const auto q = [](const std::filesystem::path& p) { return "'" + p.string() + "'"; };
  const auto r =
      run_command("timeout 180 " + chrome +
                  " --headless --no-sandbox --disable-gpu --hide-scrollbars "
                  "--force-device-scale-factor=1 --window-size=1320,760 "
                  "--virtual-time-budget=4000 " +
                  flags + " --user-data-dir=" + q(profile) + " --screenshot=" + q(file) + " '" + url + "'");
  EXPECT_TRUE(std::filesystem::exists(file)) << r.output;
  return cv::imread(file.string(), cv::IMREAD_COLOR);
}

// The bounding box of the pixels of exactly this colour (BGR) inside `area`; empty when none.
inline cv::Rect pixels_of(const cv::Mat& shot, cv::Vec3b bgr, cv::Rect area) {
  cv::Mat mask;
  cv::inRange(shot(area), cv::Scalar(bgr[0], bgr[1], bgr[2]), cv::Scalar(bgr[0], bgr[1], bgr[2]), mask);
  const cv::Rect r = cv::boundingRect(mask);
  return r.area() == 0 ? r : r + area.tl();
}

// Where the page drew a camera's image: inside its 2-pixel frame of the page's colour for that camera.
inline cv::Rect camera_area(const cv::Mat& shot, Side side) {
  const cv::Vec3b frame = side == Side::kLeft ? cv::Vec3b(140, 90, 70) : cv::Vec3b(90, 140, 70);
  const cv::Rect f = pixels_of(shot, frame, {0, 0, shot.cols, shot.rows});
  if (f.area() == 0) return f;
  return {f.x + 2, f.y + 2, f.width - 4, f.height - 4};
}

}  // namespace headtrack::test
