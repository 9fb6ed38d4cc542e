// `headtrack train --recognizer lamstar` and `headtrack track --recognizer lamstar` on simulated
// recordings (the video person in front of Middlebury cones, other people walking by): the LAMSTAR
// detector locks on the user, the SOM networks track; the errors name the file or flag.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "eval/evaluation.hpp"
#include "eval/truth.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"

namespace headtrack {
namespace {
namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

test::CommandResult run(const std::string& cmd) {
  return test::run_command(q(test::headtrack_binary()) + " " + cmd + " 2>&1");
}

TEST(LamstarCli, TrainsTracksAndRefusesWhatItCannotUse) {
  const auto data = test::data_dir();
  if (!data) GTEST_SKIP() << test::data_dir_hint();
  test::TempDir tmp;
  const fs::path& d = tmp.path();
  const std::string sim = " --data " + q(*data) + " --background middlebury:cones";
  ASSERT_EQ(
      run("simulate --out " + q(d / "train") + " --target video --trajectory training --frames 128" + sim)
          .status,
      0);
  ASSERT_EQ(run("simulate --out " + q(d / "empty") + " --target none --frames 16" + sim).status, 0);
  ASSERT_EQ(run("simulate --out " + q(d / "test") +
                " --target video:600 --trajectory sweep-x --others 2 --frames 60 --seed 5" + sim)
                .status,
            0);
  const std::string train = "train --input " + q(d / "train") + " --profiles " + q(d / "prof") +
                            " --frames 128 --ellipse-left " + sim::first_target_ellipse(d / "train");

  // Without the background snapshot there is nothing to learn the non-faces from.
  auto r = run(train + " --user u --recognizer lamstar");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("headtrack background"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(d / "prof" / "u"));

  ASSERT_EQ(run("background --input " + q(d / "empty") + " --profiles " + q(d / "prof")).status, 0);
  r = run(train + " --user u --recognizer lamstar --lamstar-window 4x4");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("--lamstar-window"), std::string::npos) << r.output;
  r = run(train + " --user u --recognizer lamstar --lamstar-window 32x42");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("LAMSTAR networks"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(d / "prof" / "u" / "left_lamstar.bin"));
  EXPECT_TRUE(fs::exists(d / "prof" / "u" / "right_lamstar.bin"));
  ASSERT_EQ(run(train + " --user plain").status, 0);

  // Tracking: the LAMSTAR detector locks on the user, the SOM networks follow.
  const std::string track =
      "track --input " + q(d / "test") + " --profiles " + q(d / "prof") + " --no-udp --serial";
  r = run(track + " --user u --recognizer lamstar --poses " + q(d / "lamstar.csv"));
  ASSERT_EQ(r.status, 0) << r.output;
  const eval::Truth truth = eval::read_truth_csv(d / "test" / "truth.csv");
  const eval::PoseFile poses = eval::read_poses_for(d / "lamstar.csv", truth);
  eval::LabelMaps labels(d / "test" / "labels", {truth.rig.width, truth.rig.height});
  const eval::Evaluation e = eval::evaluate(truth, poses.poses, &labels);
  std::printf("LAMSTAR: located %d of %d frames, correct %d, wrong face %d, non-face %d, first lock %lld\n",
              e.located, e.frames, e.correct, e.wrong_face, e.non_face,
              static_cast<long long>(e.first_lock_frame.value_or(-1)));
  EXPECT_GE(e.correct, e.frames / 2);
  EXPECT_LE(e.wrong_face + e.non_face, e.frames / 10);
  ASSERT_TRUE(e.time_to_lock_frames);
  EXPECT_LE(*e.time_to_lock_frames, 10);

  // A profile without LAMSTAR models, and a truncated model, are refused naming the file, before any
  // output is opened: no poses file, not even a temporary one, is left behind.
  r = run(track + " --user plain --recognizer lamstar --poses " + q(d / "refused.csv"));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find((d / "prof" / "plain" / "left_lamstar.bin").string()), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("--recognizer lamstar"), std::string::npos) << r.output;
  for (const auto& entry : fs::directory_iterator(d))
    EXPECT_EQ(entry.path().filename().string().find("refused.csv"), std::string::npos) << entry.path();
  const fs::path model = d / "prof" / "u" / "right_lamstar.bin";
  fs::resize_file(model, fs::file_size(model) / 2);
  r = run(track + " --user u --recognizer lamstar");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(model.string()), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("truncated"), std::string::npos) << r.output;
  r = run(track + " --user u --recognizer nonsense");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--recognizer"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace headtrack
