// A tracker config (--config), and the shading calibration's shading.yml beside valid images.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "shading/shading_calibration.hpp"
#include "track/tracker.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace headtrack;
  static const fs::path shading = [] {
    const fs::path d = fuzz::scratch() / "shading";
    fs::create_directories(d);
    for (const char* n : {"left_black.png", "left_white.png", "right_black.png", "right_white.png"})
      cv::imwrite(
          (d / n).string(),
          cv::Mat(12, 16, CV_8UC1, cv::Scalar(std::string(n).find("white") != std::string::npos ? 200 : 10)));
    return d;
  }();
  const auto [config, shading_yml] = fuzz::split2(data, size);
  const fs::path file = fuzz::scratch() / "config.yml";
  fuzz::write_text(file, config);
  try {
    track::load_tracker_config(file);
  }
  HEADTRACK_FUZZ_ALLOWED()
  fuzz::write_text(shading / "shading.yml", shading_yml);
  try {
    shading::load_shading(shading);
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
