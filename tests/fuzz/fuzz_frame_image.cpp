// Any image bytes (PNG frames, JPEG faces, PGM, BMP, TIFF, WebP): the header probe and the checked
// decode every image of every loader goes through.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "io/image_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace headtrack;
  fuzz::scratch();  // the frame limits
  io::probe_image(data, size);
  try {
    io::decode_image_checked("frame.png", data, size, cv::IMREAD_UNCHANGED);
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
