// A bank image: the input's first three bytes are the bank's face width - 1, height - 1 and number of
// vectors - 1 (so the seeds can be the fixture's real banks, of any size up to 256x256x256), the rest
// the PNG bytes, read as that bank; the same bytes then go through the image reader every other image
// goes through (header check, then decode).
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "io/image_input.hpp"
#include "net/bank_image.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace headtrack;
  if (size < 3) return 0;
  const int w = data[0] + 1, h = data[1] + 1, n = data[2] + 1;
  const auto file = fuzz::write_input("bank.png", data + 3, size - 3);
  try {
    net::load_bank_image(file, w, h, n);
  }
  HEADTRACK_FUZZ_ALLOWED()
  try {
    io::read_image(file, cv::IMREAD_GRAYSCALE, "image");
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
