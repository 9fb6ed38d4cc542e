// The Tracker's state machine on its own (thesis 5.2): RECOGNIZE until one side's recognizer finds the
// user, arbitration between the sides, TRACK in the predicted window while the detector holds, back to
// RECOGNIZE when it loses them (in the same frame with recognize_on_loss), and the 3D position from the
// stereo match. The scenes are synthetic and need no data: a textured face pasted into a textured
// background at exact integer positions, the right image shifted by a known disparity, networks trained
// by the training driver's own train_camera_nets from jittered views of the face.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "calib/stereo_calibration.hpp"
#include "scan/window_scorer.hpp"
#include "sim/rig.hpp"
#include "track/arbitration.hpp"
#include "track/front_end.hpp"
#include "track/tracker.hpp"
#include "track/training.hpp"

namespace headtrack::track {
namespace {

constexpr int kW = 36, kH = 48;
const cv::Size kImage{320, 240};

// A face-like patch: a smooth oval with darker eyes, nose and mouth, and some fine texture.
cv::Mat make_face() {
  cv::Mat f(kH + 16, kW + 16, CV_8UC1, cv::Scalar(90));
  const cv::Point c(f.cols / 2, f.rows / 2);
  cv::ellipse(f, c, {kW / 2 + 2, kH / 2 + 2}, 0, 0, 360, cv::Scalar(190), cv::FILLED);
  cv::circle(f, c + cv::Point(-8, -7), 4, cv::Scalar(40), cv::FILLED);
  cv::circle(f, c + cv::Point(8, -7), 4, cv::Scalar(40), cv::FILLED);
  cv::line(f, c + cv::Point(0, -3), c + cv::Point(-2, 6), cv::Scalar(120), 2);
  cv::ellipse(f, c + cv::Point(0, 13), {8, 3}, 0, 0, 360, cv::Scalar(70), cv::FILLED);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 6);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x)
      f.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(f.at<uint8_t>(y, x) + n(rng));
  cv::GaussianBlur(f, f, {3, 3}, 0.7);
  return f;
}

cv::Mat make_background(uint32_t seed) {
  cv::Mat noise(kImage, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat bg;
  cv::GaussianBlur(noise, bg, {0, 0}, 2.5);
  cv::normalize(bg, bg, 30, 110, cv::NORM_MINMAX);
  return bg;
}

// The face's patch pasted with its centre at `c` (integer pixels).
void paste(cv::Mat& img, const cv::Mat& face, cv::Point c) {
  const cv::Rect r(c.x - face.cols / 2, c.y - face.rows / 2, face.cols, face.rows);
  face.copyTo(img(r & cv::Rect({0, 0}, img.size())));
}

struct Scene {
  cv::Mat face = make_face();
  cv::Mat bg = make_background(11);
  sim::Rig rig{sim::RigConfig{}};
  calib::Rectification rect = calib::rectify(rig.calibration());
  CameraFrontEnd fe{kImage, std::nullopt, std::nullopt};

  // A frame with the face at `left` in the left image and `disparity` px to its left in the right one;
  // `in_right` false: the right image shows no face.
  std::pair<ImagePyramid, ImagePyramid> frame(std::optional<cv::Point> left, int disparity,
                                              bool in_right = true) {
    cv::Mat l = bg.clone(), r = bg.clone();
    if (left) {
      paste(l, face, *left);
      if (in_right) paste(r, face, *left - cv::Point(disparity, 0));
    }
    ImagePyramid pl, pr;
    fe.process(l, pl);
    fe.process(r, pr);
    for (auto* p : {&pl, &pr})
      for (auto& m : p->level) m = m.clone();  // own the pixels (level 0 is the raw image itself)
    return {std::move(pl), std::move(pr)};
  }
};

// A profile trained on 512 jittered views of the face (sub-pixel shifts, +-3 % gain), as a training
// recording gives them, by the training driver's own network training.
Profile make_profile(const Scene& s) {
  scan::WindowScorer scorer(kW, kH);
  net::SomBank set(kW, kH, 512);
  std::vector<uint8_t> v(set.length());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> shift(-0.7, 0.7), gain(0.97, 1.03);
  cv::Mat canvas(kH * 2, kW * 2, CV_8UC1);
  for (int i = 0; i < 512; ++i) {
    canvas.setTo(cv::Scalar(60));
    cv::Mat moved;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, shift(rng), 0, 1, shift(rng));
    cv::warpAffine(s.face, moved, m, s.face.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    moved.convertTo(moved, CV_8UC1, gain(rng));
    paste(canvas, moved, {kW, kH});
    scorer.gather(canvas, {kW, kH}, v.data());
    set.push_back(v.data());
  }
  Profile p;
  p.user = "synthetic";
  p.face = {kW, kH};
  p.left = train_camera_nets(set, 1, kernels::active());
  p.right = p.left;
  return p;
}

class TrackerStates : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene();
    profile_ = new Profile(make_profile(*scene_));
  }
  static void TearDownTestSuite() {
    delete profile_;
    delete scene_;
  }
  Tracker make(const TrackerConfig& c = {}) { return Tracker(*profile_, c, scene_->rect.Q, kImage); }
  Pose step(Tracker& t, int64_t id, std::optional<cv::Point> at, int disparity = 40, bool in_right = true) {
    auto [l, r] = scene_->frame(at, disparity, in_right);
    return t.process(id, l, r);
  }
  static Scene* scene_;
  static Profile* profile_;
};
Scene* TrackerStates::scene_ = nullptr;
Profile* TrackerStates::profile_ = nullptr;

TEST(Arbitration, TheFoundSideWithTheLowerSadLeftOnATie) {
  SideCandidate l, r;
  EXPECT_EQ(arbitrate(l, r), Side::kNone);
  l.found = true;
  l.sad = 500;
  EXPECT_EQ(arbitrate(l, r), Side::kLeft);
  r.found = true;
  r.sad = 400;
  EXPECT_EQ(arbitrate(l, r), Side::kRight);
  r.sad = 500;
  EXPECT_EQ(arbitrate(l, r), Side::kLeft) << "a tie goes to the left side";
  l.found = false;
  EXPECT_EQ(arbitrate(l, r), Side::kRight);
  r.found = false;
  r.sad = 1;  // a low SAD that did not pass (threshold or background test) is not a lock
  EXPECT_EQ(arbitrate(l, r), Side::kNone);
}

TEST_F(TrackerStates, RecognizesThenTracksTheFaceAsItMoves) {
  Tracker t = make();
  EXPECT_EQ(t.mode(), Mode::kRecognize);
  const Pose none = step(t, 0, std::nullopt);
  EXPECT_FALSE(none.located);
  EXPECT_EQ(none.mode, Mode::kRecognize);
  EXPECT_EQ(t.mode(), Mode::kRecognize) << "nobody in view: still recognizing";

  cv::Point at(150, 110);
  const Pose lock = step(t, 1, at);
  ASSERT_TRUE(lock.located);
  EXPECT_EQ(lock.mode, Mode::kRecognize) << "the lock frame was processed in RECOGNIZE";
  EXPECT_EQ(t.mode(), Mode::kTrack);
  EXPECT_LE(lock.confidence, TrackerConfig{}.recognition_threshold);
  EXPECT_NEAR(lock.centre.x, at.x, 1.5);
  EXPECT_NEAR(lock.centre.y, at.y, 1.5);
  // The face moves 3 px right and 1 px down a frame: the tracker follows it in its window.
  for (int k = 2; k < 14; ++k) {
    at += cv::Point(3, 1);
    const Pose p = step(t, k, at);
    ASSERT_TRUE(p.located) << "frame " << k;
    EXPECT_EQ(p.mode, Mode::kTrack) << "frame " << k;
    EXPECT_NEAR(p.centre.x, at.x, 1.5) << "frame " << k;
    EXPECT_NEAR(p.centre.y, at.y, 1.5) << "frame " << k;
    EXPECT_LE(p.confidence, TrackerConfig{}.detection_threshold) << "frame " << k;
  }
}

TEST_F(TrackerStates, ThreeDimensionsFromTheStereoMatchAndTheRig) {
  Tracker t = make();
  const int d = 40;  // z = f b / d
  const double z = scene_->rig.focal_px() * scene_->rig.baseline_mm() / d;
  Pose p;
  for (int k = 0; k < 8; ++k) p = step(t, k, cv::Point(160, 120), d);
  ASSERT_TRUE(p.valid);
  EXPECT_NEAR(p.disparity, d, 0.3);
  EXPECT_NEAR(p.raw_mm.z, z, 0.01 * z);
  EXPECT_NEAR(p.smoothed_mm.z, z, 0.01 * z);
  // The centre of the 320x240 image is on the optical axis: x and y near 0.
  EXPECT_NEAR(p.raw_mm.x, 0, 0.02 * z);
  EXPECT_NEAR(p.raw_mm.y, 0, 0.02 * z);
}

TEST_F(TrackerStates, LosesTheFaceAndRecognizesAgain) {
  Tracker t = make();
  ASSERT_TRUE(step(t, 0, cv::Point(150, 110)).located);
  ASSERT_EQ(t.mode(), Mode::kTrack);
  const Pose gone = step(t, 1, std::nullopt);
  EXPECT_FALSE(gone.located) << "nobody in view: the detector loses the track";
  EXPECT_EQ(t.mode(), Mode::kRecognize);
  EXPECT_EQ(gone.side, Side::kNone);
  const Pose back = step(t, 2, cv::Point(90, 140));
  EXPECT_TRUE(back.located) << "recognized again where it came back";
  EXPECT_NEAR(back.centre.x, 90, 1.5);
  EXPECT_EQ(t.mode(), Mode::kTrack);
}

TEST_F(TrackerStates, AJumpOutOfThePredictedWindowIsRecognizedInTheSameFrame) {
  for (bool recognize_on_loss : {true, false}) {
    SCOPED_TRACE(recognize_on_loss ? "recognize_on_loss" : "recognize next frame");
    TrackerConfig c;
    c.recognize_on_loss = recognize_on_loss;
    Tracker t = make(c);
    ASSERT_TRUE(step(t, 0, cv::Point(80, 100)).located);
    ASSERT_TRUE(step(t, 1, cv::Point(80, 100)).located);
    // 150 px away: far outside the detector's 2w x 2h window around the prediction.
    const Pose jumped = step(t, 2, cv::Point(230, 130));
    if (recognize_on_loss) {
      ASSERT_TRUE(jumped.located);
      EXPECT_EQ(jumped.mode, Mode::kRecognize);
      EXPECT_NEAR(jumped.centre.x, 230, 1.5);
    } else {
      EXPECT_FALSE(jumped.located);
      EXPECT_EQ(jumped.mode, Mode::kTrack) << "lost in TRACK mode; recognition waits for the next frame";
      EXPECT_EQ(t.mode(), Mode::kRecognize);
      const Pose next = step(t, 3, cv::Point(230, 130));
      ASSERT_TRUE(next.located);
      EXPECT_NEAR(next.centre.x, 230, 1.5);
    }
  }
}

TEST_F(TrackerStates, ArbitrationLocksOnTheSideThatSeesTheUser) {
  // Only the left camera sees the face: the left side is tracked. Only the right one: the right side.
  Tracker t = make();
  const Pose left = step(t, 0, cv::Point(150, 110), 40, /*in_right=*/false);
  ASSERT_TRUE(left.located);
  EXPECT_EQ(left.side, Side::kLeft);

  // The right camera alone: a frame whose left image is empty and right image has the face.
  Tracker u = make();
  auto [l, r] = scene_->frame(cv::Point(150, 110), 40);
  auto [empty_l, empty_r] = scene_->frame(std::nullopt, 0);
  const Pose right = u.process(0, empty_l, r);
  ASSERT_TRUE(right.located);
  EXPECT_EQ(right.side, Side::kRight);
  EXPECT_NEAR(right.centre.x, 110, 1.5) << "the face's centre in the right image";
}

TEST_F(TrackerStates, ResetForgetsTheTrack) {
  Tracker t = make();
  ASSERT_TRUE(step(t, 0, cv::Point(150, 110)).located);
  ASSERT_EQ(t.mode(), Mode::kTrack);
  t.reset();
  EXPECT_EQ(t.mode(), Mode::kRecognize);
  const Pose p = step(t, 1, cv::Point(150, 110));
  EXPECT_EQ(p.mode, Mode::kRecognize) << "the frame after reset() recognizes";
  EXPECT_TRUE(p.located);
}

}  // namespace
}  // namespace headtrack::track
