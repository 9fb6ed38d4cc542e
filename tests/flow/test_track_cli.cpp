// `headtrack track`: the flow graph by default, the serial runner with --serial, the same poses file.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/simulation.hpp"
#include "support/test_support.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

std::string bin() {
  return q(test::headtrack_binary());
}

TEST(TrackCli, RunsTheGraphByDefaultAndTheSerialRunnerOnRequest) {
  test::TempDir tmp;
  const fs::path root = tmp.path();
  // The simulator's stock dummy face (an ORL face) needs the shared data; "image:" of a drawn blob does not.
  cv::Mat face(120, 100, CV_8U);
  cv::RNG rng(7);
  rng.fill(face, cv::RNG::UNIFORM, 10, 40);
  cv::circle(face, {50, 60}, 30, cv::Scalar(200), cv::FILLED);
  cv::circle(face, {40, 50}, 5, cv::Scalar(60), cv::FILLED);
  cv::circle(face, {60, 50}, 5, cv::Scalar(60), cv::FILLED);
  ASSERT_TRUE(cv::imwrite((root / "face.png").string(), face));
  const std::string target = " --target image:" + (root / "face.png").string() + "@0,0,100,120 --noise 1";
  auto r = test::run_command(bin() + " simulate --out " + q(root / "train") + target +
                             " --trajectory training --frames 512");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(bin() + " simulate --out " + q(root / "test") + target +
                        " --trajectory exit-x --frames 60 --seed 3");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(bin() + " train --input " + q(root / "train") + " --user u --profiles " +
                        q(root / "profiles") + " --ellipse-left " +
                        sim::first_target_ellipse(root / "train"));
  ASSERT_EQ(r.status, 0) << r.output;

  const std::string base = bin() + " track --input " + q(root / "test") + " --user u --profiles " +
                           q(root / "profiles") + " --no-udp";
  const auto g = test::run_command(base + " --threads 2 --poses " + q(root / "graph.csv"));
  ASSERT_EQ(g.status, 0) << g.output;
  EXPECT_NE(g.output.find("flow graph, 2 threads"), std::string::npos) << g.output;
  const auto s = test::run_command(base + " --serial --poses " + q(root / "serial.csv"));
  ASSERT_EQ(s.status, 0) << s.output;
  EXPECT_NE(s.output.find("serial runner"), std::string::npos) << s.output;
  // The poses must be of a tracker that found the face, not of one that never locked (which passed
  // before: two empty-handed runs give equal files too).
  int located = -1, valid = -1, tracking = -1;
  long first = -2;
  const size_t at = g.output.find("face located in ");
  ASSERT_NE(at, std::string::npos) << g.output;
  ASSERT_EQ(std::sscanf(
                g.output.c_str() + at,
                "face located in %d frames, 3D position in %d; tracking mode in %d; first lock at frame %ld",
                &located, &valid, &tracking, &first),
            4)
      << g.output;
  EXPECT_GE(first, 0) << "the tracker never locked";
  EXPECT_LE(first, 2);
  // The target walks out of the view and back (exit-x). Measured 2026-12-17: located in 26 of the 60
  // frames, a 3D position in 12, first lock at frame 0; asserted at about 1.5x fewer.
  EXPECT_GE(located, 18) << g.output;
  EXPECT_GE(valid, 8) << g.output;
  std::ifstream a(root / "graph.csv"), b(root / "serial.csv");
  const std::string ga((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_FALSE(ga.empty());
  EXPECT_EQ(ga, sb) << "the graph's poses file is the serial runner's, byte for byte";

  const auto bad = test::run_command(base + " --serial --threads 2");
  EXPECT_NE(bad.status, 0) << bad.output;
  EXPECT_NE(bad.output.find("--threads"), std::string::npos) << bad.output;

  // --pace: the recording's 60 frames at 30 fps, at 4 x: no sooner than 59 / 30 / 4 s after the first
  // frame (a lower bound only), and the same poses as the run at full speed.
  const auto t0 = std::chrono::steady_clock::now();
  const auto paced = test::run_command(base + " --pace=4 -v --poses " + q(root / "paced.csv"));
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(paced.status, 0) << paced.output;
  EXPECT_GE(took, 59.0 / 30.0 / 4.0) << paced.output;
  EXPECT_NE(paced.output.find("paced at 4 x the recorded rate"), std::string::npos) << paced.output;
  std::ifstream c(root / "paced.csv");
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(c)), {}), ga);
  // --verbose says what the run opened; --quiet leaves the notes and debug lines out.
  EXPECT_NE(paced.output.find("headtrack: debug: source recording:"), std::string::npos) << paced.output;
  EXPECT_NE(paced.output.find("headtrack: debug: profile u"), std::string::npos) << paced.output;
  const auto quiet = test::run_command(base + " -q --frames 5");
  ASSERT_EQ(quiet.status, 0) << quiet.output;
  EXPECT_EQ(quiet.output.find("headtrack: "), std::string::npos) << quiet.output;
  EXPECT_NE(quiet.output.find("5 frames in"), std::string::npos)
      << "the results still print: " << quiet.output;
}

}  // namespace
}  // namespace headtrack
