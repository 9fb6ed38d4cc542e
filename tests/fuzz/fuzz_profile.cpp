// profile.yml beside valid bank images of a 16x20 face (1 recognizer, 1 detector, 1 tracker vector),
// then background.yml beside valid background images: both loaded.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "net/bank_image.hpp"
#include "track/profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace headtrack;
  static const fs::path profiles = [] {
    const fs::path p = fuzz::scratch() / "profiles";
    fs::create_directories(p / "u");
    fs::create_directories(p / "background");
    net::SomBank bank(16, 20, 1);
    std::vector<uint8_t> v(bank.length(), 100);
    bank.push_back(v.data());
    for (const char* side : {"left", "right"})
      for (const char* kind : {"recognizer", "detector", "tracker"})
        net::save_bank_image(p / "u" / (std::string(side) + "_" + kind + ".png"), bank);
    const cv::Mat bg(12, 16, CV_8UC1, cv::Scalar(40));
    cv::imwrite((p / "background" / "left.png").string(), bg);
    cv::imwrite((p / "background" / "right.png").string(), bg);
    return p;
  }();
  const auto [profile, background] = fuzz::split2(data, size);
  fuzz::write_text(profiles / "u" / "profile.yml", profile);
  fuzz::write_text(profiles / "background" / "background.yml", background);
  try {
    track::load_profile(profiles, "u");
  }
  HEADTRACK_FUZZ_ALLOWED()
  try {
    track::load_background(profiles, cv::Size(16, 12));
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
