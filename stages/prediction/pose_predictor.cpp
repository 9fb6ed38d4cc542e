#include "prediction/pose_predictor.hpp"

#include <cmath>
#include <stdexcept>

namespace headtrack::prediction {

namespace {

// The initial uncertainty of the velocity and acceleration (a head that may be moving at start).
constexpr double kInitialVelocityMmS = 500;
constexpr double kInitialAccelerationMmS2 = 5000;

}  // namespace

const char* to_string(MotionModel m) {
  switch (m) {
    case MotionModel::kNone:
      return "none";
    case MotionModel::kLinear:
      return "linear";
    case MotionModel::kVelocity:
      return "velocity";
    case MotionModel::kAcceleration:
      return "acceleration";
  }
  return "?";
}

std::optional<MotionModel> parse_motion_model(const std::string& s) {
  for (MotionModel m :
       {MotionModel::kNone, MotionModel::kLinear, MotionModel::kVelocity, MotionModel::kAcceleration}) {
    if (s == to_string(m)) return m;
  }
  return std::nullopt;
}

void validate(const PredictorConfig& c) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(c.ahead_s) || c.ahead_s < 0 || c.ahead_s > 1) {
    throw std::invalid_argument("ahead: must be 0 to 1000 ms");
  }
  for (int k = 0; k < 3; ++k) {
    if (!finite(c.measurement_mm[k]) || c.measurement_mm[k] <= 0) {
      throw std::invalid_argument("measurement_mm: every axis must be a positive number");
    }
  }
  if (!finite(c.acceleration_mm_s2) || c.acceleration_mm_s2 <= 0) {
    throw std::invalid_argument("acceleration_mm_s2: must be a positive number");
  }
  if (!finite(c.significance) || c.significance < 0) {
    throw std::invalid_argument("significance: must be 0 or more");
  }
  if (!finite(c.gate) || c.gate <= 0) throw std::invalid_argument("gate: must be a positive number");
  if (c.max_rejected < 1) throw std::invalid_argument("max_rejected: must be at least 1");
  if (!finite(c.smoothing_lag_frames) || c.smoothing_lag_frames < 0) {
    throw std::invalid_argument("smoothing_lag_frames: must be 0 or more");
  }
  if (!finite(c.max_gap_s) || c.max_gap_s <= 0) throw std::invalid_argument("max_gap_s: must be positive");
}

PosePredictor::PosePredictor(const PredictorConfig& config) : c_(config) {
  validate(c_);
}

void PosePredictor::reset() {
  have_ = false;
  rejected_ = 0;
  smoothed_count_ = 0;
}

void PosePredictor::start(double t, const cv::Point3d& raw) {
  const double z[3] = {raw.x, raw.y, raw.z};
  for (int k = 0; k < 3; ++k) {
    Axis& a = axis_[k];
    a.x = {z[k], 0, 0};
    a.p = cv::Matx33d::zeros();
    a.p(0, 0) = c_.measurement_mm[k] * c_.measurement_mm[k];
    a.p(1, 1) = kInitialVelocityMmS * kInitialVelocityMmS;
    if (states() == 3) a.p(2, 2) = kInitialAccelerationMmS2 * kInitialAccelerationMmS2;
  }
  t_seen_ = t;
  frame_s_ = 0;  // no frame interval yet: no lag to make up
  rejected_ = 0;
}

void PosePredictor::advance(double dt) {
  // x <- F x, P <- F P F' + Q, with Q = s^2 G G' (a random acceleration step of sd s per frame,
  // Bar-Shalom's discrete white-noise models).
  const bool ca = states() == 3;
  const cv::Matx33d f(1, dt, ca ? dt * dt / 2 : 0,  //
                      0, 1, ca ? dt : 0,            //
                      0, 0, ca ? 1 : 0);
  const cv::Vec3d g(dt * dt / 2, dt, ca ? 1 : 0);
  const double s2 = c_.acceleration_mm_s2 * c_.acceleration_mm_s2;
  const cv::Matx33d q = s2 * (g * g.t());
  for (Axis& a : axis_) {
    a.x = f * a.x;
    a.p = f * a.p * f.t() + q;
  }
}

double PosePredictor::innovation_sd(const cv::Point3d& z) const {
  const double zs[3] = {z.x, z.y, z.z};
  double worst = 0;
  for (int k = 0; k < 3; ++k) {
    const double s = axis_[k].p(0, 0) + c_.measurement_mm[k] * c_.measurement_mm[k];
    worst = std::max(worst, std::abs(zs[k] - axis_[k].x[0]) / std::sqrt(s));
  }
  return worst;
}

void PosePredictor::correct(const cv::Point3d& z) {
  const double zs[3] = {z.x, z.y, z.z};
  for (int k = 0; k < 3; ++k) {
    Axis& a = axis_[k];
    const double s = a.p(0, 0) + c_.measurement_mm[k] * c_.measurement_mm[k];
    const cv::Vec3d gain(a.p(0, 0) / s, a.p(1, 0) / s, a.p(2, 0) / s);
    const double innovation = zs[k] - a.x[0];
    a.x += gain * innovation;
    // P <- (I - K H) P, H = (1 0 0); symmetric again against rounding.
    const cv::Matx13d row0(a.p(0, 0), a.p(0, 1), a.p(0, 2));
    a.p -= gain * row0;
    a.p = 0.5 * (a.p + a.p.t());
  }
}

cv::Point3d PosePredictor::extrapolate(double ahead) const {
  double out[3];
  for (int k = 0; k < 3; ++k) {
    const Axis& a = axis_[k];
    // A rate counts by how far it stands out of its own uncertainty: u^2 / (u^2 + s^2) with u the rate
    // in standard deviations (at rest the estimated velocity is noise, u about 1, and barely counts;
    // moving, u is large and it counts whole).
    auto significant = [&](int i) {
      if (c_.significance == 0) return a.x[i];
      const double sd2 = std::max(a.p(i, i), 1e-300);
      const double u2 = a.x[i] * a.x[i] / sd2;
      const double s2 = c_.significance * c_.significance;
      return a.x[i] * (u2 / (u2 + s2));
    };
    out[k] = a.x[0] + significant(1) * ahead + (states() == 3 ? significant(2) * ahead * ahead / 2 : 0.0);
  }
  return {out[0], out[1], out[2]};
}

std::optional<cv::Point3d> PosePredictor::push(double t, const std::optional<cv::Point3d>& raw,
                                               const std::optional<cv::Point3d>& smoothed) {
  if (have_ && t < t_) reset();  // time ran backwards (a new recording): start again
  t_ = t;
  if (have_ && t - t_seen_ > c_.max_gap_s) reset();

  if (c_.model == MotionModel::kNone || c_.model == MotionModel::kLinear) {
    if (smoothed) {
      if (smoothed_count_ > 0 && t > ts1_) {
        s0_ = s1_;
        ts0_ = ts1_;
        smoothed_count_ = 2;
      } else {
        smoothed_count_ = 1;
      }
      s1_ = *smoothed;
      ts1_ = t;
      t_seen_ = t;
      have_ = true;
    }
    if (!have_) return std::nullopt;
    if (c_.model == MotionModel::kNone || smoothed_count_ < 2) return s1_;
    const double steps = (t + c_.ahead_s - ts1_) / (ts1_ - ts0_);
    return s1_ + (s1_ - s0_) * steps;
  }

  const std::optional<cv::Point3d>& z = c_.input_smoothed ? smoothed : raw;
  if (z) {
    if (!have_) {
      start(t, *z);
      have_ = true;
    } else {
      const double dt = t - t_seen_;
      // Tentatively advance a copy: a refused measurement leaves the state at its last accepted time.
      const Axis saved[3] = {axis_[0], axis_[1], axis_[2]};
      advance(dt);
      if (innovation_sd(*z) <= c_.gate) {
        correct(*z);
        frame_s_ = dt;
        t_seen_ = t;
        rejected_ = 0;
      } else {
        for (int k = 0; k < 3; ++k) axis_[k] = saved[k];
        ++rejected_total_;
        if (++rejected_ >= c_.max_rejected) start(t, *z);  // the head did move: follow it
      }
    }
  }
  if (!have_) return std::nullopt;
  // A median of the last n positions of a steady motion is the position (n - 1) / 2 frames back.
  const double lag = c_.input_smoothed ? c_.smoothing_lag_frames * frame_s_ : 0.0;
  return extrapolate(t + c_.ahead_s - t_seen_ + lag);
}

}  // namespace headtrack::prediction
