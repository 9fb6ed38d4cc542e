// truth.csv, then "\n====\n", then poses.csv: read, checked against each other and evaluated (the
// thesis's measures, without label maps).
#include <sstream>

#include "eval/evaluation.hpp"
#include "eval/truth.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace headtrack;
  const auto [truth_text, poses_text] = fuzz::split2(data, size);
  fuzz::scratch();
  try {
    std::istringstream in{std::string(truth_text)};
    const eval::Truth truth = eval::parse_truth_csv(in, "truth.csv");
    const auto poses_file = fuzz::scratch() / "poses.csv";
    fuzz::write_text(poses_file, poses_text);
    const eval::PoseFile poses = eval::read_poses_for(poses_file, truth);
    eval::evaluate(truth, poses.poses, nullptr);
  }
  HEADTRACK_FUZZ_ALLOWED()
  return 0;
}
