// Training from a recording gives the same profile whatever its frame format: a simulated training
// recording written as PNG and as PGM (by `simulate --frame-format pgm`, and by `record --frame-format
// pgm` from the PNG one) holds the same frames, and `train_user` on each gives banks equal byte for byte.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <string>
#include <utility>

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

// `train --banks K` and `train --add` from the command line: a short session (128 frames, the least two
// banks take), the banks in the profile, the refusals before any work, and a profile left whole by them.
TEST(TrainingBanks, BanksAndAddFromTheCommandLine) {
  test::TempDir tmp;
  const fs::path& root = tmp.path();
  const std::string h = q(test::headtrack_binary());
  const std::string face = sim::write_blob_face(root).string() + "@0,0,100,120";
  auto r = test::run_command(h + " simulate --target image:" + face +
                             " --noise 1 --trajectory training --frames 128 --seed 2 --out " + q(root / "s"));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string ellipse = sim::first_target_ellipse(root / "s");
  const std::string train = h + " train --input " + q(root / "s") + " --user u --profiles " + q(root / "p") +
                            " --frames 128 --ellipse-left " + ellipse;
  r = test::run_command(train + " --banks 3");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("needs at least 192 training frames"), std::string::npos) << r.output;
  r = test::run_command(train + " --add");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("no profile for 'u'"), std::string::npos) << r.output;
  r = test::run_command(train + " --banks 2 --bank-split appearance");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2 recognizer banks per camera, parted by appearance"), std::string::npos)
      << r.output;
  EXPECT_EQ(track::load_profile(root / "p", "u").bank_count(), 2);
  const std::string before = read_bytes(root / "p" / "u" / "profile.yml");
  // A face window other than the profile's is refused before the work, the profile untouched.
  const track::Ellipse e = track::parse_ellipse(ellipse);
  r = test::run_command(h + " train --input " + q(root / "s") + " --user u --profiles " + q(root / "p") +
                        " --frames 128 --add --ellipse-left " + std::to_string(e.centre.x) + "," +
                        std::to_string(e.centre.y) + "," + std::to_string(e.size.width + 2) + "," +
                        std::to_string(e.size.height));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("face window"), std::string::npos) << r.output;
  EXPECT_EQ(read_bytes(root / "p" / "u" / "profile.yml"), before);
  r = test::run_command(train + " --add --force");
  EXPECT_EQ(r.status, 2) << r.output;
  // Another session's bank added: three in all, the new one from that recording.
  r = test::run_command(train + " --add");
  ASSERT_EQ(r.status, 0) << r.output;
  const track::Profile p = track::load_profile(root / "p", "u");
  ASSERT_EQ(p.bank_count(), 3);
  EXPECT_EQ(p.bank_split, track::BankSplit::kSessions);
  EXPECT_EQ(p.extra_banks[1].frames, 128);
  EXPECT_EQ(p.training_frames, 256);
  EXPECT_TRUE(fs::exists(root / "p" / "u" / "bank2_right_tracker.png"));
}

// `train --auto-ellipse` places the training ellipse on the face OpenCV's cascade is surest of: on the
// README's simulated training scene (a face about 40 px wide at 1.7 m before a Middlebury scene) the
// cascade also fires on the background, on boxes up to twice the face's (venus: 110 px), and the
// largest box (the rule before) was the background on 11 of 16 scenes tried. Four of those here: real
// faces (the franck.mp4 video, two ORL subjects) before four backgrounds.
TEST(AutoEllipse, FindsTheFaceNotALargerBackgroundDetection) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  test::TempDir tmp;
  const std::string h = q(test::headtrack_binary());
  const std::pair<const char*, const char*> scenes[] = {
      {"video", "cones"}, {"orl:20", "venus"}, {"video:300", "tsukuba"}, {"orl:5", "teddy"}};
  int k = 0;
  for (const auto& [target, background] : scenes) {
    SCOPED_TRACE(std::string(target) + " before " + background);
    const fs::path rec = tmp.path() / ("s" + std::to_string(k));
    const fs::path profiles = tmp.path() / ("p" + std::to_string(k++));
    auto r = test::run_command(h + " simulate --out " + q(rec) + " --target " + target + " --data " +
                               q(*data) + " --trajectory training --background middlebury:" + background +
                               " --frames 16 --seed 3");
    ASSERT_EQ(r.status, 0) << r.output;
    r = test::run_command(h + " train --input " + q(rec) + " --user u --profiles " + q(profiles) +
                          " --auto-ellipse --frames 16");
    ASSERT_EQ(r.status, 0) << r.output;
    std::smatch m;
    ASSERT_TRUE(
        std::regex_search(r.output, m, std::regex(R"(auto ellipse \(left\): (\d+),(\d+),(\d+),(\d+))")))
        << r.output;
    const auto truth = track::parse_ellipse(sim::first_target_ellipse(rec));
    EXPECT_NEAR(std::stoi(m[1]), truth.centre.x, 8) << r.output;
    EXPECT_NEAR(std::stoi(m[2]), truth.centre.y, 8) << r.output;
    EXPECT_NEAR(std::stoi(m[3]), truth.size.width, truth.size.width / 2) << r.output;
  }
}

}  // namespace
}  // namespace headtrack
