// A recording folder: meta.yml, then "\n====\n", then timestamps.csv; frames 000000..000002 are small
// valid PNGs and, beside them, PGMs (a meta.yml with version 2 and frame_format: pgm reads those). Opened
// and read to the end.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "io/recording.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  using namespace headtrack;
  static const fs::path dir = [] {
    const fs::path d = fuzz::scratch() / "rec";
    fs::create_directories(d / "left");
    fs::create_directories(d / "right");
    const cv::Mat frame(6, 8, CV_8UC1, cv::Scalar(77));
    for (int i = 0; i < 3; ++i) {
      for (const auto format : {io::FrameFormat::kPng, io::FrameFormat::kPgm}) {
        cv::imwrite((d / "left" / io::frame_file_name(i, format)).string(), frame);
        cv::imwrite((d / "right" / io::frame_file_name(i, format)).string(), frame);
      }
    }
    return d;
  }();
  const auto [meta, stamps] = fuzz::split2(data, size);
  fuzz::write_text(dir / "meta.yml", meta);
  fuzz::write_text(dir / "timestamps.csv", stamps);
  try {
    io::RecordingSource source(dir);
    cv::Mat l, r;
    io::FrameInfo info;
    while (source.read(l, r, info)) {
    }
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
