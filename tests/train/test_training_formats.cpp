// Training from a recording gives the same profile whatever its frame format: a simulated training
// recording written as PNG and as PGM (by `simulate --frame-format pgm`, and by `record --frame-format
// pgm` from the PNG one) holds the same frames, and `train_user` on each gives banks equal byte for byte.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <string>

#include "io/frame_source.hpp"
#include "io/recording.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Every file of the user's profile folder but profile.yml (which says when and from what it was trained).
std::map<std::string, std::string> bank_files(const fs::path& profiles, const std::string& user) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(profiles / user)) {
    if (e.path().filename() != "profile.yml") files[e.path().filename().string()] = read_bytes(e.path());
  }
  return files;
}

std::map<std::string, std::string> train(const fs::path& recording, const fs::path& profiles) {
  auto source = io::open_source(recording.string());
  track::Rig rig = track::open_rig(recording.string(), source->size(), std::nullopt, std::nullopt);
  track::TrainOptions opt;
  opt.user = "blob";
  opt.left = track::parse_ellipse(sim::first_target_ellipse(recording));
  track::save_profile(profiles, track::train_user(*source, rig, opt));
  return bank_files(profiles, "blob");
}

TEST(TrainingFormats, PngAndPgmRecordingsTrainTheSameBanks) {
  test::TempDir tmp;
  const fs::path& root = tmp.path();
  const std::string face = sim::write_blob_face(root).string() + "@0,0,100,120";
  const std::string simulate = q(test::headtrack_binary()) + " simulate --target image:" + face +
                               " --noise 1 --trajectory training --frames 512 --seed 1 --out ";
  auto r = test::run_command(simulate + q(root / "png"));
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(simulate + q(root / "pgm") + " --frame-format pgm");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(q(test::headtrack_binary()) + " record --input " + q(root / "png") + " --out " +
                        q(root / "copy") + " --frame-format pgm");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(io::read_meta(root / "png").frame_format, io::FrameFormat::kPng);
  EXPECT_EQ(io::read_meta(root / "pgm").frame_format, io::FrameFormat::kPgm);
  EXPECT_EQ(io::read_meta(root / "copy").frame_format, io::FrameFormat::kPgm);
  EXPECT_TRUE(fs::exists(root / "pgm" / "left" / "000511.pgm"));
  EXPECT_TRUE(fs::exists(root / "copy" / "right" / "000511.pgm"));
  // The simulator's other files are the same whatever the frame format (the truth, the calibration).
  EXPECT_EQ(read_bytes(root / "png" / "truth.csv"), read_bytes(root / "pgm" / "truth.csv"));
  EXPECT_EQ(read_bytes(root / "png" / "timestamps.csv"), read_bytes(root / "copy" / "timestamps.csv"));

  const auto from_png = train(root / "png", root / "profiles_png");
  ASSERT_GE(from_png.size(), 6u);  // three banks per camera
  EXPECT_EQ(train(root / "pgm", root / "profiles_pgm"), from_png);
  EXPECT_EQ(train(root / "copy", root / "profiles_copy"), from_png);
}

}  // namespace
}  // namespace headtrack
