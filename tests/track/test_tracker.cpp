// The Tracker's state machine on its own (thesis 5.2): RECOGNIZE until one side's recognizer finds the
// user, arbitration between the sides, TRACK in the predicted window while the detector holds, back to
// RECOGNIZE when it loses them (in the same frame with recognize_on_loss), and the 3D position from the
// stereo match. The scenes are synthetic and need no data: a textured face pasted into a textured
// background at exact integer positions, the right image shifted by a known disparity, networks trained
// by the training driver's own train_camera_nets from jittered views of the face.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <random>

#include "calib/stereo_calibration.hpp"
#include "io/frame_source.hpp"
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

// Fine texture (seeded noise, slightly blurred) over a drawn patch.
cv::Mat textured(cv::Mat f, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 6);
  for (int y = 0; y < f.rows; ++y)
    for (int x = 0; x < f.cols; ++x)
      f.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(f.at<uint8_t>(y, x) + n(rng));
  cv::GaussianBlur(f, f, {3, 3}, 0.7);
  return f;
}

// A face-like patch: a smooth oval with darker eyes, nose and mouth, and some fine texture.
cv::Mat make_face() {
  cv::Mat f(kH + 16, kW + 16, CV_8UC1, cv::Scalar(90));
  const cv::Point c(f.cols / 2, f.rows / 2);
  cv::ellipse(f, c, {kW / 2 + 2, kH / 2 + 2}, 0, 0, 360, cv::Scalar(190), cv::FILLED);
  cv::circle(f, c + cv::Point(-8, -7), 4, cv::Scalar(40), cv::FILLED);
  cv::circle(f, c + cv::Point(8, -7), 4, cv::Scalar(40), cv::FILLED);
  cv::line(f, c + cv::Point(0, -3), c + cv::Point(-2, 6), cv::Scalar(120), 2);
  cv::ellipse(f, c + cv::Point(0, 13), {8, 3}, 0, 0, 360, cv::Scalar(70), cv::FILLED);
  return textured(f, 7);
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

// `count` jittered views of `face` (sub-pixel shifts, +-3 % gain) appended to `set`, as a training
// recording gives them.
void add_views(net::SomBank& set, const cv::Mat& face, int count, uint32_t seed) {
  scan::WindowScorer scorer(kW, kH);
  std::vector<uint8_t> v(set.length());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> shift(-0.7, 0.7), gain(0.97, 1.03);
  cv::Mat canvas(kH * 2, kW * 2, CV_8UC1);
  for (int i = 0; i < count; ++i) {
    canvas.setTo(cv::Scalar(60));
    cv::Mat moved;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, shift(rng), 0, 1, shift(rng));
    cv::warpAffine(face, moved, m, face.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    moved.convertTo(moved, CV_8UC1, gain(rng));
    paste(canvas, moved, {kW, kH});
    scorer.gather(canvas, {kW, kH}, v.data());
    set.push_back(v.data());
  }
}

// A profile trained on 512 jittered views of the face, by the training driver's own network training.
Profile make_profile(const Scene& s) {
  net::SomBank set(kW, kH, 512);
  add_views(set, s.face, 512, 3);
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

// --- Several recognizer banks per side (issue 17 item 4) ------------------------------------------------

// Another look of the user (the head turned, glasses, another light): darker skin, wider-set eyes
// behind dark frames, a beard. The first face's networks do not take it for the user (over 9 %).
cv::Mat make_other_look() {
  cv::Mat f(kH + 16, kW + 16, CV_8UC1, cv::Scalar(170));
  const cv::Point c(f.cols / 2, f.rows / 2);
  cv::ellipse(f, c, {kW / 2 + 2, kH / 2 + 2}, 0, 0, 360, cv::Scalar(115), cv::FILLED);
  cv::rectangle(f, c + cv::Point(-15, -11), c + cv::Point(-3, -3), cv::Scalar(20), cv::FILLED);
  cv::rectangle(f, c + cv::Point(3, -11), c + cv::Point(15, -3), cv::Scalar(20), cv::FILLED);
  cv::ellipse(f, c + cv::Point(0, 15), {12, 8}, 0, 0, 360, cv::Scalar(45), cv::FILLED);
  return textured(f, 9);
}

Profile profile_from(const net::SomBank& set, int banks, BankSplit split) {
  Profile p;
  p.user = "synthetic";
  p.face = {kW, kH};
  p.training_frames = static_cast<int>(set.count());
  train_banks(p, set, set, banks, split, 1, kernels::active());
  return p;
}

bool same_bank(const net::SomBank& a, const net::SomBank& b) {
  return a.count() == b.count() && a.data() == b.data();
}

TEST(RecognizerBanks, OneBankIsTheProfileTrainedFromTheWholeSession) {
  net::SomBank set(kW, kH, 512);
  add_views(set, make_face(), 512, 3);
  const Profile p = profile_from(set, 1, BankSplit::kAppearance);
  EXPECT_EQ(p.bank_count(), 1);
  EXPECT_EQ(p.bank_split, BankSplit::kNone);
  EXPECT_EQ(p.bank0_frames, 512);
  // Exactly the networks train_user built before there were banks: the whole session, seeds 1 and 3.
  const CameraNets l = train_camera_nets(set, 1, kernels::active());
  const CameraNets r = train_camera_nets(set, 3, kernels::active());
  EXPECT_TRUE(same_bank(p.left.recognizer, l.recognizer));
  EXPECT_TRUE(same_bank(p.left.detector, l.detector));
  EXPECT_TRUE(same_bank(p.left.tracker, l.tracker));
  EXPECT_TRUE(same_bank(p.right.detector, r.detector));
  EXPECT_TRUE(same_bank(p.right.tracker, r.tracker));
}

TEST(RecognizerBanks, TimeAndAppearanceSplits) {
  // 512 frames: the two looks in alternating stretches of 64 (the user turns away and back).
  const cv::Mat a = make_face(), b = make_other_look();
  net::SomBank set(kW, kH, 512);
  for (int k = 0; k < 8; ++k) add_views(set, k % 2 == 0 ? a : b, 64, 20 + static_cast<uint32_t>(k));
  const auto time = split_training(set, set, 3, BankSplit::kTime);
  ASSERT_EQ(time.size(), 3U);
  EXPECT_EQ(time[0].size() + time[1].size() + time[2].size(), 512U);
  EXPECT_EQ(time[0].front(), 0U);
  EXPECT_EQ(time[2].back(), 511U);
  for (const auto& part : time) EXPECT_TRUE(std::is_sorted(part.begin(), part.end()));
  // By appearance, the two looks fall into two banks whatever their places in the session.
  const auto looks = split_training(set, set, 2, BankSplit::kAppearance);
  ASSERT_EQ(looks.size(), 2U);
  for (const auto& part : looks) {
    ASSERT_EQ(part.size(), 256U);
    const bool first_look = (part.front() / 64) % 2 == 0;
    for (size_t i : part) EXPECT_EQ((i / 64) % 2 == 0, first_look) << "frame " << i;
  }
  EXPECT_THROW(split_training(set, set, 9, BankSplit::kTime), std::invalid_argument);
  net::SomBank short_set(kW, kH, 100);
  add_views(short_set, a, 100, 5);
  EXPECT_THROW(split_training(short_set, short_set, 2, BankSplit::kTime), std::invalid_argument)
      << "two banks need 128 frames";
}

TEST(RecognizerBanks, TwoBanksRecognizeBothHalvesWhereOneHalfsBankMissesTheOther) {
  Scene scene;
  const cv::Mat look_b = make_other_look();
  net::SomBank session(kW, kH, 512), first_half(kW, kH, 256);
  add_views(session, scene.face, 256, 3);
  add_views(first_half, scene.face, 256, 3);
  add_views(session, look_b, 256, 4);
  const Profile two = profile_from(session, 2, BankSplit::kTime);
  ASSERT_EQ(two.bank_count(), 2);
  EXPECT_EQ(two.bank0_frames, 256);
  EXPECT_EQ(two.extra_banks[0].frames, 256);
  const Profile half = profile_from(first_half, 1, BankSplit::kTime);
  const auto recognize = [&](const Profile& p, const cv::Mat& face, cv::Point at) {
    Tracker t(p, TrackerConfig{}, scene.rect.Q, kImage);
    scene.face = face;
    auto [l, r] = scene.frame(at, 40);
    return t.process(0, l, r);
  };
  const cv::Mat look_a = scene.face.clone();
  for (const cv::Point at : {cv::Point(150, 110), cv::Point(90, 140)}) {
    const Pose a2 = recognize(two, look_a, at);
    ASSERT_TRUE(a2.located) << "the first half's look";
    EXPECT_EQ(a2.bank, 0);
    EXPECT_NEAR(a2.centre.x, at.x, 1.5);
    EXPECT_NEAR(a2.centre.y, at.y, 1.5);
    const Pose b2 = recognize(two, look_b, at);
    ASSERT_TRUE(b2.located) << "the second half's look";
    EXPECT_EQ(b2.bank, 1);
    EXPECT_NEAR(b2.centre.x, at.x, 1.5);
    EXPECT_NEAR(b2.centre.y, at.y, 1.5);
    EXPECT_TRUE(recognize(half, look_a, at).located);
    const Pose b1 = recognize(half, look_b, at);
    EXPECT_FALSE(b1.located) << "one bank of the first half took the other look at " << b1.confidence << " %";
  }
  // Two sessions (train --add): the first half's profile with the second half's banks added.
  net::SomBank second_half(kW, kH, 256);
  add_views(second_half, look_b, 256, 4);
  Profile merged = half;
  add_banks(merged, profile_from(second_half, 1, BankSplit::kTime));
  ASSERT_EQ(merged.bank_count(), 2);
  EXPECT_EQ(merged.bank_split, BankSplit::kSessions);
  EXPECT_EQ(merged.training_frames, 512);
  const Pose bm = recognize(merged, look_b, {150, 110});
  EXPECT_TRUE(bm.located);
  EXPECT_EQ(bm.bank, 1);
  Profile other_size = profile_from(second_half, 1, BankSplit::kTime);
  other_size.face = {kW + 2, kH};
  EXPECT_THROW(add_banks(merged, other_size), std::invalid_argument);
  // The second look is tracked by the bank that recognized it, frame after frame.
  scene.face = look_b;
  Tracker t(two, TrackerConfig{}, scene.rect.Q, kImage);
  cv::Point at(120, 100);
  for (int k = 0; k < 10; ++k, at += cv::Point(3, 1)) {
    auto [l, r] = scene.frame(at, 40);
    const Pose p = t.process(k, l, r);
    ASSERT_TRUE(p.located) << "frame " << k;
    EXPECT_EQ(p.mode, k == 0 ? Mode::kRecognize : Mode::kTrack) << "frame " << k;
    EXPECT_EQ(p.bank, 1) << "frame " << k;
    EXPECT_NEAR(p.centre.x, at.x, 1.5) << "frame " << k;
  }
}

TEST(RecognizerBanks, ProfileVersionTwoRoundTripsAndVersionOneStillLoads) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("headtrack_banks_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  net::SomBank session(kW, kH, 512);
  add_views(session, make_face(), 256, 3);
  add_views(session, make_other_look(), 256, 4);
  Profile two = profile_from(session, 2, BankSplit::kAppearance);
  two.rig = {kImage, 400, 60};
  two.trained_at = "2026-12-18T06:00:00Z";
  two.trained_from = "synthetic";
  save_profile(dir, two);
  const Profile back = load_profile(dir, "synthetic");
  ASSERT_EQ(back.bank_count(), 2);
  EXPECT_EQ(back.bank_split, BankSplit::kAppearance);
  EXPECT_EQ(back.bank0_frames, two.bank0_frames);
  EXPECT_EQ(back.extra_banks[0].frames, two.extra_banks[0].frames);
  for (int k = 0; k < 2; ++k) {
    for (bool left : {true, false}) {
      EXPECT_TRUE(same_bank(back.nets(k, left).recognizer, two.nets(k, left).recognizer)) << k << left;
      EXPECT_TRUE(same_bank(back.nets(k, left).detector, two.nets(k, left).detector)) << k << left;
      EXPECT_TRUE(same_bank(back.nets(k, left).tracker, two.nets(k, left).tracker)) << k << left;
    }
  }
  const auto yml = [&] {
    std::ifstream in(dir / "synthetic" / "profile.yml");
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_NE(yml().find("version: 2"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "synthetic" / "bank1_right_tracker.png"));
  // A one-bank profile is written as version 1 (as before banks; any headtrack reads it), and loads.
  Profile one = profile_from(session, 1, BankSplit::kTime);
  one.rig = two.rig;
  save_profile(dir, one);
  const std::string v1 = yml();
  EXPECT_NE(v1.find("version: 1"), std::string::npos);
  EXPECT_EQ(v1.find("extra_banks"), std::string::npos);
  EXPECT_EQ(v1.find("bank_split"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "synthetic" / "bank1_left_recognizer.png")) << "replaced whole";
  const Profile loaded = load_profile(dir, "synthetic");
  EXPECT_EQ(loaded.bank_count(), 1);
  EXPECT_TRUE(same_bank(loaded.left.recognizer, one.left.recognizer));
  // Version 1 with banks, or version 2 without them, is refused naming the file.
  const auto rewrite = [&](const std::string& from, const std::string& to) {
    std::string t = yml();
    t.replace(t.find(from), from.size(), to);
    std::ofstream(dir / "synthetic" / "profile.yml") << t;
  };
  rewrite("version: 1", "version: 2");
  try {
    load_profile(dir, "synthetic");
    ADD_FAILURE() << "version 2 without extra_banks loaded";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs 'extra_banks'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("profile.yml"), std::string::npos) << e.what();
  }
  save_profile(dir, two);
  rewrite("version: 2", "version: 1");
  EXPECT_THROW(load_profile(dir, "synthetic"), io::InputError);
  save_profile(dir, two);
  fs::remove(dir / "synthetic" / "bank1_left_detector.png");
  try {
    load_profile(dir, "synthetic");
    ADD_FAILURE() << "a missing bank image loaded";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bank1_left_detector.png"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST_F(TrackerStates, ACopyOfTheBankChangesNoPose) {
  // A second bank equal to the first: every window ties, and ties go to bank 0, so the poses are the
  // one-bank tracker's (only the count of windows scored doubles).
  Profile twice = *profile_;
  twice.extra_banks.push_back({profile_->left, profile_->right, 512, "synthetic"});
  twice.bank_split = BankSplit::kTime;
  Tracker one = make(), two(twice, TrackerConfig{}, scene_->rect.Q, kImage);
  cv::Point at(150, 110);
  for (int k = 0; k < 12; ++k, at += cv::Point(k == 6 ? 60 : 3, 1)) {
    auto [l, r] = scene_->frame(k == 4 ? std::nullopt : std::optional<cv::Point>(at), 40);
    const Pose a = one.process(k, l, r), b = two.process(k, l, r);
    EXPECT_EQ(a.located, b.located) << "frame " << k;
    EXPECT_EQ(a.mode, b.mode) << "frame " << k;
    EXPECT_EQ(a.centre, b.centre) << "frame " << k;
    EXPECT_EQ(a.confidence, b.confidence) << "frame " << k;
    EXPECT_EQ(a.smoothed_mm, b.smoothed_mm) << "frame " << k;
    if (b.located) {
      EXPECT_EQ(b.bank, 0) << "frame " << k;
    }
  }
}

}  // namespace
}  // namespace headtrack::track
