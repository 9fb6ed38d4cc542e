#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "prediction/pose_predictor.hpp"

namespace headtrack::prediction {
namespace {

constexpr double kFps = 60;
constexpr uint32_t kSeed = 20261217;

PredictorConfig config(MotionModel m, double ahead_ms) {
  PredictorConfig c;
  c.model = m;
  c.ahead_s = ahead_ms / 1000;
  return c;
}

cv::Point3d ramp(double t) {
  return {100 + 300 * t, -20 - 80 * t, 1500 + 150 * t};  // mm, a steady walk (mm/s per axis)
}

double norm(const cv::Point3d& p) {
  return std::sqrt(p.dot(p));
}

TEST(PosePredictor, ModelsByName) {
  for (MotionModel m :
       {MotionModel::kNone, MotionModel::kLinear, MotionModel::kVelocity, MotionModel::kAcceleration}) {
    EXPECT_EQ(parse_motion_model(to_string(m)), m);
  }
  EXPECT_FALSE(parse_motion_model("kalman").has_value());
}

TEST(PosePredictor, RefusesConfigsOutOfRangeNamingTheField) {
  PredictorConfig c;
  c.ahead_s = -0.01;
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = {};
  c.measurement_mm[2] = 0;
  try {
    validate(c);
    FAIL() << "zero measurement noise accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("measurement_mm"), std::string::npos) << e.what();
  }
  c = {};
  c.acceleration_mm_s2 = std::nan("");
  EXPECT_THROW(validate(c), std::invalid_argument);
  c = {};
  c.max_rejected = 0;
  EXPECT_THROW(PosePredictor{c}, std::invalid_argument);
}

TEST(PosePredictor, NothingToPredictBeforeTheFirstPosition) {
  PosePredictor p(config(MotionModel::kVelocity, 20));
  EXPECT_FALSE(p.push(0.0, std::nullopt, std::nullopt).has_value());
  EXPECT_TRUE(p.push(1 / kFps, cv::Point3d(1, 2, 3), cv::Point3d(1, 2, 3)).has_value());
}

TEST(PosePredictor, NoneIsTheSmoothedPosition) {
  PosePredictor p(config(MotionModel::kNone, 40));
  const auto out = p.push(0.5, cv::Point3d(9, 9, 9), cv::Point3d(1, 2, 3));
  ASSERT_TRUE(out);
  EXPECT_EQ(*out, cv::Point3d(1, 2, 3));
}

TEST(PosePredictor, LinearExtrapolatesTheLastStepByTheTimeAhead) {
  PosePredictor p(config(MotionModel::kLinear, 25));
  p.push(0.0, std::nullopt, cv::Point3d(100, 0, 1000));
  const auto out = p.push(0.05, std::nullopt, cv::Point3d(110, -5, 1000));  // 200 mm/s, -100 mm/s
  ASSERT_TRUE(out);
  EXPECT_NEAR(out->x, 115, 1e-9);
  EXPECT_NEAR(out->y, -7.5, 1e-9);
  EXPECT_NEAR(out->z, 1000, 1e-9);
}

PredictorConfig exact(MotionModel m, double ahead_ms) {
  PredictorConfig c = config(m, ahead_ms);
  c.significance = 0;        // the whole estimated rate, however uncertain
  c.input_smoothed = false;  // these tests hand the same exact positions as raw and smoothed
  return c;
}

TEST(PosePredictor, VelocityModelFollowsAConstantVelocityExactly) {
  PosePredictor p(exact(MotionModel::kVelocity, 20));
  std::optional<cv::Point3d> out;
  for (int i = 0; i < 120; ++i) {
    const double t = i / kFps;
    out = p.push(t, ramp(t), ramp(t));
  }
  ASSERT_TRUE(out);
  EXPECT_LT(norm(*out - ramp(119 / kFps + 0.020)), 0.05);
}

TEST(PosePredictor, AccelerationModelFollowsAConstantAcceleration) {
  auto fall = [](double t) { return cv::Point3d(0, 100 + 2000 * t * t, 1500); };  // 4 m/s^2 in y
  PosePredictor ca(exact(MotionModel::kAcceleration, 40));
  PosePredictor cv_(exact(MotionModel::kVelocity, 40));
  std::optional<cv::Point3d> a, v;
  for (int i = 0; i < 60; ++i) {
    const double t = i / kFps;
    a = ca.push(t, fall(t), fall(t));
    v = cv_.push(t, fall(t), fall(t));
  }
  const cv::Point3d truth = fall(59 / kFps + 0.040);
  EXPECT_LT(norm(*a - truth), 0.2);
  EXPECT_GT(norm(*v - truth), 3 * norm(*a - truth));  // the velocity model lags a steady acceleration
}

// Seeded noise on the raw positions (sd 0.1, 0.1, 0.3 mm per frame, several times what the tracker
// shows at rest on the simulator's still faces: bench_prediction's rest jitter, max 0.01 / 0.00 /
// 0.07 mm): on a ramp, the position predicted 20 ms
// ahead is much nearer the truth then than the smoothed position; at rest it adds at most 0.5 mm of
// jitter over the four-frame median the tracker sends today, where the whole estimated velocity
// (significance 0) would add more.
struct Noisy {
  std::mt19937 rng{kSeed};
  std::normal_distribution<double> n{0, 1};
  cv::Point3d operator()(const cv::Point3d& p) {
    return p + cv::Point3d(0.1 * n(rng), 0.1 * n(rng), 0.3 * n(rng));
  }
};

cv::Point3d median4(std::vector<cv::Point3d>& last, const cv::Point3d& p) {
  last.push_back(p);
  if (last.size() > 4) last.erase(last.begin());
  auto med = [&](auto get) {
    std::vector<double> v;
    for (const auto& q : last) v.push_back(get(q));
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  };
  return {med([](const cv::Point3d& q) { return q.x; }), med([](const cv::Point3d& q) { return q.y; }),
          med([](const cv::Point3d& q) { return q.z; })};
}

TEST(PosePredictor, OnARampPredictionHalvesTheErrorOfNoPrediction) {
  SCOPED_TRACE(testing::Message() << "seed " << kSeed);
  Noisy noisy;
  PosePredictor none(config(MotionModel::kNone, 20)), vel(config(MotionModel::kVelocity, 20));
  std::vector<cv::Point3d> last;
  double e_none = 0, e_vel = 0;
  int n = 0;
  for (int i = 0; i < 240; ++i) {
    const double t = i / kFps;
    const cv::Point3d raw = noisy(ramp(t));
    const cv::Point3d smoothed = median4(last, raw);
    const auto a = none.push(t, raw, smoothed);
    const auto b = vel.push(t, raw, smoothed);
    if (i < 30) continue;  // settling
    const cv::Point3d truth = ramp(t + 0.020);
    e_none += norm(*a - truth);
    e_vel += norm(*b - truth);
    ++n;
  }
  e_none /= n;
  e_vel /= n;
  EXPECT_LT(e_vel, 0.5 * e_none) << "mean error: none " << e_none << " mm, velocity " << e_vel << " mm";
}

cv::Point3d worst_deviation(const std::vector<cv::Point3d>& v, const cv::Point3d& from) {
  cv::Point3d w(0, 0, 0);
  for (const cv::Point3d& p : v) {
    const cv::Point3d d = p - from;
    w = {std::max(w.x, std::abs(d.x)), std::max(w.y, std::abs(d.y)), std::max(w.z, std::abs(d.z))};
  }
  return w;
}

TEST(PosePredictor, AtRestAddsNoJitterOverTheMedian) {
  SCOPED_TRACE(testing::Message() << "seed " << kSeed);
  Noisy noisy;
  const cv::Point3d rest(150, 0, 1540);
  PosePredictor vel(config(MotionModel::kVelocity, 20)), whole(exact(MotionModel::kVelocity, 20));
  std::vector<cv::Point3d> last, med, out, out_whole;
  for (int i = 0; i < 600; ++i) {
    const double t = i / kFps;
    const cv::Point3d raw = noisy(rest);
    const cv::Point3d m = median4(last, raw);
    const cv::Point3d v = *vel.push(t, raw, m), w = *whole.push(t, raw, m);
    if (i < 30) continue;
    med.push_back(m);
    out.push_back(v);
    out_whole.push_back(w);
  }
  const cv::Point3d jm = worst_deviation(med, rest), jv = worst_deviation(out, rest),
                    jw = worst_deviation(out_whole, rest);
  EXPECT_LE(jv.x, jm.x + 0.5);
  EXPECT_LE(jv.y, jm.y + 0.5);
  EXPECT_LE(jv.z, jm.z + 0.5) << "median " << jm << ", velocity " << jv;
  EXPECT_GT(jw.z, jv.z) << "the significance weighting changes nothing at rest: whole " << jw << ", weighted "
                        << jv;
}

TEST(PosePredictor, AStereoMismatchIsRefusedAndARealJumpFollowed) {
  PredictorConfig c = config(MotionModel::kVelocity, 0);
  c.input_smoothed = false;  // the gate on the raw positions (the median would hide one frame)
  PosePredictor p(c);
  const cv::Point3d rest(150, 0, 1540);
  for (int i = 0; i < 60; ++i) p.push(i / kFps, rest, rest);
  // One frame 400 mm too far (a wrong stereo match): the output stays put.
  const auto out = p.push(60 / kFps, rest + cv::Point3d(0, 0, 400), rest);
  EXPECT_LT(norm(*out - rest), 0.5);
  EXPECT_EQ(p.rejected_total(), 1);
  // The head really is elsewhere (three frames in a row): followed.
  const cv::Point3d there = rest + cv::Point3d(200, 0, 0);
  std::optional<cv::Point3d> last;
  for (int i = 61; i < 64; ++i) last = p.push(i / kFps, there, there);
  EXPECT_LT(norm(*last - there), 1.0);
}

TEST(PosePredictor, ALongGapOrTimeRunningBackStartsAgain) {
  PredictorConfig c = exact(MotionModel::kVelocity, 20);
  c.max_gap_s = 0.1;
  PosePredictor p(c);
  for (int i = 0; i < 30; ++i) p.push(i / kFps, ramp(i / kFps), ramp(i / kFps));
  // Short loss (two frames): predicted on from the track.
  const auto bridged = p.push(31 / kFps, std::nullopt, std::nullopt);
  ASSERT_TRUE(bridged);
  EXPECT_LT(norm(*bridged - ramp(31 / kFps + 0.020)), 0.5);
  // Longer than max_gap_s: nothing until a position comes.
  EXPECT_FALSE(p.push(40 / kFps, std::nullopt, std::nullopt).has_value());
  const auto restarted = p.push(41 / kFps, cv::Point3d(0, 0, 900), cv::Point3d(0, 0, 900));
  ASSERT_TRUE(restarted);
  EXPECT_EQ(*restarted, cv::Point3d(0, 0, 900));  // no velocity yet: the position itself
  // A new recording (time back at 0): no velocity carried over from the old one.
  const auto again = p.push(0.0, cv::Point3d(5, 5, 1000), cv::Point3d(5, 5, 1000));
  EXPECT_EQ(*again, cv::Point3d(5, 5, 1000));
}

}  // namespace
}  // namespace headtrack::prediction
