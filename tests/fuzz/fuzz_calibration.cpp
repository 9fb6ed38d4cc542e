// calib.yml: loaded, and when accepted rectified (the maps at its image size).
#include "calib/stereo_calibration.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace headtrack;
  const auto file = fuzz::write_input("calib.yml", data, size);
  try {
    const calib::StereoCalibration c = calib::load_calibration(file);
    calib::rectify(c);
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
