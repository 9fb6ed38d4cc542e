// The window-only front end (issue 19): while the tracker is locked, the front end shades, rectifies
// and reduces only what the tracker will read of the frame (Tracker::plan), and the tracker requires
// whatever else it reads (a loss recognized in the same frame, a stereo match outside the band). The
// poses must be those of the full-frame front end bit for bit, serial and on the graph, on varied
// recordings: a fast sweep (a third of the frame rate, so three times the motion per frame), exits at
// the image's edges (losses and re-locks), a shaded sensor with its shading calibration and a
// rectification that is not the identity, and the real face video before a real stereo background
// with other people (shared data).
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "engine/flow/bodies.hpp"
#include "engine/flow/graph_runner.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/pose_compare.hpp"
#include "support/test_support.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"
#include "track/training.hpp"

namespace headtrack::engine::flow {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

void simulate(const fs::path& out, const std::string& args) {
  const auto r = test::run_command(q(test::headtrack_binary()) + " simulate --out " + q(out) + " " + args);
  ASSERT_EQ(r.status, 0) << r.output;
}

// The recording's calibration with lens distortion and a small rotation added, so the rig's
// rectification is a real remap (the simulator's rig is ideal, and its front end skips it).
void distort_calibration(const fs::path& recording) {
  const fs::path file = recording / "calib.yml";
  cv::FileStorage in(file.string(), cv::FileStorage::READ);
  ASSERT_TRUE(in.isOpened()) << file;
  cv::Mat k1, d1, k2, d2, r, t;
  cv::Size size;
  in["K1"] >> k1;
  in["D1"] >> d1;
  in["K2"] >> k2;
  in["D2"] >> d2;
  in["R"] >> r;
  in["T"] >> t;
  in["image_size"] >> size;
  const std::vector<std::string> keys = in.root().keys();
  in.release();
  d1 = (cv::Mat_<double>(1, 5) << -0.08, 0.02, 0.001, -0.0005, 0);
  d2 = (cv::Mat_<double>(1, 5) << -0.06, 0.015, -0.0008, 0.0004, 0);
  const cv::Mat tilt = (cv::Mat_<double>(3, 3) << 1, -0.004, 0, 0.004, 1, 0.002, 0, -0.002, 1);
  r = tilt * r;
  cv::FileStorage outf(file.string(), cv::FileStorage::WRITE);
  outf << "K1" << k1 << "D1" << d1 << "K2" << k2 << "D2" << d2 << "R" << r << "T" << t;
  if (!size.empty()) outf << "image_size" << size;
}

class WindowFrontEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const fs::path root = dir_->path();
    const std::string blob =
        "--target image:" + sim::write_blob_face(root).string() + "@0,0,100,120 --noise 1 ";
    simulate(root / "train", blob + "--trajectory training --frames 128 --seed 1");
    simulate(root / "fast", blob + "--trajectory sweep-x --frames 90 --fps 10 --seed 2");
    simulate(root / "exit_x", blob + "--trajectory exit-x --frames 90 --seed 3");
    simulate(root / "exit_y", blob + "--trajectory exit-y --frames 90 --fps 15 --seed 4");
    // A shaded sensor, its flat fields, and a rig that rectifies.
    const std::string sensor = "--vignetting 0.3 --gain-sigma 0.04 --offset 6 --offset-sigma 2 --seed 5 ";
    simulate(root / "shaded", blob + sensor + "--trajectory sweep-z --frames 90");
    simulate(root / "white", sensor + "--shading-target white --frames 16 --noise 1");
    simulate(root / "black", sensor + "--shading-target black --frames 16 --noise 1");
    const auto c =
        test::run_command(q(test::headtrack_binary()) + " calibrate shading --black " + q(root / "black") +
                          " --white " + q(root / "white") + " --out " + q(root / "shading"));
    ASSERT_EQ(c.status, 0) << c.output;
    distort_calibration(root / "shaded");
    profile_ = new track::Profile(train(root / "train"));
    // The real face video (franck.mp4) before a real stereo background, two other people.
    const auto data = test::data_dir();
    if (data) {
      const std::string video = "--target video --data " + q(*data) + " --noise 1 ";
      simulate(root / "video_train", video + "--trajectory training --frames 128 --seed 6");
      simulate(root / "video",
               video + "--trajectory sweep-x --frames 90 --others 2 --background middlebury:cones --seed 7");
      video_profile_ = new track::Profile(train(root / "video_train"));
    }
  }
  static void TearDownTestSuite() {
    delete profile_;
    delete video_profile_;
    profile_ = video_profile_ = nullptr;
    delete dir_;
    dir_ = nullptr;
  }

  static track::Profile train(const fs::path& recording) {
    auto source = io::open_source(recording.string());
    track::Rig rig = track::open_rig(recording.string(), source->size(), std::nullopt, std::nullopt);
    track::TrainOptions opt;
    opt.user = "u";
    opt.frames = 128;
    opt.left = track::parse_ellipse(sim::first_target_ellipse(recording));
    return track::train_user(*source, rig, opt);
  }

  struct Run {
    std::vector<track::Pose> poses;
    int tracked = 0;   // frames in TRACK mode
    int windowed = 0;  // frames whose front end ran window-only
    // Of those, the mean share of the reduced levels' pixels (levels 1 and 2, both sides) computed in the
    // end (level 0 is the raw image itself where the rig neither shades nor rectifies).
    double computed = 0;
  };

  static Run run(const std::string& recording, const track::Profile& profile, bool window,
                 const std::optional<GraphOptions>& graph, bool shaded = false) {
    const fs::path rec = dir_->path() / recording;
    auto source = io::open_source(rec.string());
    track::Rig rig =
        track::open_rig(rec.string(), source->size(), std::nullopt,
                        shaded ? std::optional<fs::path>(dir_->path() / "shading") : std::nullopt);
    if (shaded) {
      EXPECT_TRUE(rig.left->rectifies() && rig.right->rectifies()) << "the rig must rectify";
      EXPECT_TRUE(rig.left->corrects_shading() && rig.right->corrects_shading());
    }
    track::TrackerConfig config;
    config.window_front_end = window;
    track::Tracker tracker(profile, config, rig.rectification.Q, source->size());
    Run result;
    Outputs out;
    out.on_pose = [&](const FrameWork& w) {
      result.poses.push_back(w.pose);
      result.tracked += w.pose.mode == track::Mode::kTrack;
      if (w.left.partial() || w.right.partial()) {
        ++result.windowed;
        double done = 0, all = 0;
        for (int lv = 1; lv < track::kLevels; ++lv) {
          done += w.left.computed(lv).area() + w.right.computed(lv).area();
          all += 2.0 * static_cast<double>(w.left.level[static_cast<size_t>(lv)].total());
        }
        result.computed += done / all;
      }
    };
    if (graph) {
      run_graph(*source, rig, tracker, out, *graph);
    } else {
      run_serial(*source, rig, tracker, out);
    }
    if (result.windowed > 0) result.computed /= result.windowed;
    return result;
  }

  static void compare(const std::string& recording, const track::Profile& profile, bool shaded = false) {
    const Run full = run(recording, profile, false, std::nullopt, shaded);
    ASSERT_FALSE(full.poses.empty()) << recording;
    EXPECT_EQ(full.windowed, 0) << recording << ": window_front_end off computes every frame in full";
    GraphOptions two;
    two.tokens = 2;
    GraphOptions four;
    four.tokens = 4;
    four.threads = 2;
    for (const auto& [name, graph] : {std::pair{std::string("serial"), std::optional<GraphOptions>()},
                                      std::pair{std::string("graph, 2 tokens"), std::optional(two)},
                                      std::pair{std::string("graph, 4 tokens"), std::optional(four)}}) {
      const Run window = run(recording, profile, true, graph, shaded);
      std::string what = recording;
      what += ", " + name;
      test::expect_identical(full.poses, window.poses, what);
      std::printf("%s: %zu frames, %d tracking, %d window-only (%.1f %% of levels 1-2 computed)\n",
                  what.c_str(), window.poses.size(), window.tracked, window.windowed, 100 * window.computed);
      // The window path ran: most tracking frames, and over a small part of the images.
      EXPECT_GT(window.windowed, window.tracked / 2) << what;
      EXPECT_LT(window.computed, 0.6) << what;
    }
    // The recording went through both modes (locks, losses, re-locks).
    int recognized = 0;
    for (const auto& p : full.poses) recognized += p.mode == track::Mode::kRecognize;
    EXPECT_GT(full.tracked, 0) << recording;
    EXPECT_GT(recognized, 0) << recording;
  }

  static test::TempDir* dir_;
  static track::Profile* profile_;
  static track::Profile* video_profile_;
};

test::TempDir* WindowFrontEnd::dir_ = nullptr;
track::Profile* WindowFrontEnd::profile_ = nullptr;
track::Profile* WindowFrontEnd::video_profile_ = nullptr;

TEST_F(WindowFrontEnd, FastSweepGivesTheFullFramePosesBitForBit) {
  compare("fast", *profile_);
}

TEST_F(WindowFrontEnd, ExitsAtTheEdgesGiveTheFullFramePosesBitForBit) {
  compare("exit_x", *profile_);
  compare("exit_y", *profile_);
}

TEST_F(WindowFrontEnd, ShadingAndRectificationGiveTheFullFramePosesBitForBit) {
  compare("shaded", *profile_, true);
}

TEST_F(WindowFrontEnd, RealFaceVideoGivesTheFullFramePosesBitForBit) {
  if (video_profile_ == nullptr) HEADTRACK_MISSING() << test::data_dir_hint();
  compare("video", *video_profile_);
}

}  // namespace
}  // namespace headtrack::engine::flow
