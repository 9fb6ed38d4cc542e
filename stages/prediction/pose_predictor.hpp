// Prediction of the head's 3D position a time ahead (thesis 7.2: "prediction of the head's position"
// cuts the latency a display sees). Fed the tracker's positions with their camera times, in frame
// order, it says where the head will be `ahead` seconds after the latest frame.
//
// Models (the `model` field):
//  none      the latest smoothed position (what headtrack sends without prediction).
//  linear    the thesis's own predictor (5.2 (10)) stretched in time: the smoothed position plus the
//            last step's velocity times `ahead`, p_k + (p_k - p_{k-1}) * ahead / dt.
//  velocity  a Kalman filter per axis on the smoothed positions with a constant-velocity state
//            (position, velocity) and white-noise acceleration: x + v * (ahead + the median's lag). The
//            velocity counts in the extrapolation by how far it stands out of its own uncertainty
//            (`significance`), so at rest, where the estimated velocity is noise, the prediction adds almost
//            no jitter.
//  acceleration  the same with (position, velocity, acceleration): x + v T + a T^2 / 2.
// A measurement further than `gate` standard deviations from the filter's prediction is not taken (a
// stereo mismatch); after `max_rejected` of them in a row the filter starts again from the latest one
// (the head did move). A gap of more than `max_gap_s` without a position, or a lost track, starts
// again too.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace headtrack::prediction {

enum class MotionModel { kNone, kLinear, kVelocity, kAcceleration };
const char* to_string(MotionModel m);
// "none", "linear", "velocity", "acceleration"; nullopt for anything else.
std::optional<MotionModel> parse_motion_model(const std::string& s);

struct PredictorConfig {
  MotionModel model = MotionModel::kVelocity;
  double ahead_s = 0;  // how far ahead of the latest frame's camera time
  // The Kalman models: the standard deviation of one frame's raw position per axis (mm), and of the
  // head's acceleration (mm/s^2, the process noise: larger follows faster turns, smaller is quieter).
  cv::Vec3d measurement_mm{0.6, 0.6, 3.0};
  double acceleration_mm_s2 = 1500;
  // How many of its own standard deviations the estimated velocity (and acceleration) must stand out
  // before it fully counts in the extrapolation: the prediction adds no jitter at rest. 0: always.
  double significance = 2;
  double gate = 6;       // standard deviations of the innovation
  int max_rejected = 3;  // measurements in a row outside the gate before starting again
  double max_gap_s = 0.25;
  // The Kalman models' input: the smoothed positions (default), whose median keeps a one-frame pixel
  // flip of the face window out, with the median's lag made up in the extrapolation (a median of the
  // last n positions of a steady motion is the position (n - 1) / 2 frames back: 1.5 for the
  // tracker's four), or the raw ones.
  bool input_smoothed = true;
  double smoothing_lag_frames = 1.5;
};

// Throws std::invalid_argument naming the field when a value is out of range (negative ahead, noise
// not positive, ...).
void validate(const PredictorConfig& c);

class PosePredictor {
 public:
  explicit PosePredictor(const PredictorConfig& config = {});

  // One frame: its camera time (s, increasing), and the tracker's raw and smoothed positions when it
  // has a 3D position (valid), else nullopt. Returns the position predicted `ahead_s` after t, or
  // nullopt while the predictor has no position (no valid pose since the last start).
  std::optional<cv::Point3d> push(double t_s, const std::optional<cv::Point3d>& raw_mm,
                                  const std::optional<cv::Point3d>& smoothed_mm);
  // Forgets everything (the track was lost).
  void reset();

  const PredictorConfig& config() const { return c_; }
  int rejected_total() const { return rejected_total_; }  // measurements the gate refused, in all

 private:
  // Per-axis Kalman state: x (position, velocity[, acceleration]), its covariance P.
  struct Axis {
    cv::Vec3d x{0, 0, 0};
    cv::Matx33d p = cv::Matx33d::zeros();
  };
  void start(double t, const cv::Point3d& raw);
  void advance(double dt);  // every axis to the next frame's time
  // The innovation's size in standard deviations for each axis, after advance().
  double innovation_sd(const cv::Point3d& z) const;
  void correct(const cv::Point3d& z);
  cv::Point3d extrapolate(double ahead) const;
  int states() const { return c_.model == MotionModel::kAcceleration ? 3 : 2; }

  PredictorConfig c_;
  bool have_ = false;   // a position to predict from
  double t_ = 0;        // time of the latest frame pushed
  double t_seen_ = 0;   // time of the latest accepted position
  double frame_s_ = 0;  // the latest interval between accepted positions
  Axis axis_[3];
  int rejected_ = 0, rejected_total_ = 0;
  // linear/none: the last two smoothed positions and their times.
  cv::Point3d s1_, s0_;
  double ts1_ = 0, ts0_ = 0;
  int smoothed_count_ = 0;
};

}  // namespace headtrack::prediction
