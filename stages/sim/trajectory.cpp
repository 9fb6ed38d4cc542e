#include "sim/trajectory.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

#include "io/frame_source.hpp"
#include "io/strict_number.hpp"
#include "io/text_input.hpp"

namespace headtrack::sim {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

int axis_index(char a) {
  return a == 'x' ? 0 : a == 'y' ? 1 : 2;
}

void read_csv(const std::filesystem::path& file, std::vector<double>& frames,
              std::vector<cv::Vec3d>& points) {
  io::TextLines in(file, "trajectory file");
  std::string line;
  while (in.next(line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto f = io::split_fields(line, ',');
    std::optional<double> v[4];
    bool ok = f.size() == 4;
    for (size_t i = 0; ok && i < 4; ++i) {
      v[i] = io::parse_real(f[i]);
      ok = v[i].has_value() && std::abs(*v[i]) <= 1e7;
    }
    if (!ok) {
      // A header row: line 1, whose first field is a name, not a number.
      if (in.line_number() == 1 && !f.empty() && !io::parse_real(f[0])) continue;
      throw io::InputError(fmt::format("{}: expected frame,x_mm,y_mm,z_mm (finite numbers)", in.where()));
    }
    if (!(*v[3] > 0)) throw io::InputError(fmt::format("{}: z_mm must be positive", in.where()));
    if (*v[0] < 0) throw io::InputError(fmt::format("{}: frame must not be negative", in.where()));
    if (!frames.empty() && *v[0] <= frames.back()) {
      throw io::InputError(fmt::format("{}: frames must increase", in.where()));
    }
    frames.push_back(*v[0]);
    points.emplace_back(*v[1], *v[2], *v[3]);
  }
  if (frames.empty()) throw io::InputError(fmt::format("{}: no trajectory rows", file.string()));
}

}  // namespace

Trajectory::Trajectory(const TrajectoryConfig& c, const Rig& rig, int frames) : c_(c), fps_(rig.fps()) {
  RigConfig rc;
  rc.baseline_mm = rig.baseline_mm();
  const cv::Vec3d sweet = sweet_spot(rc);
  using K = TrajectoryConfig::Kind;
  center_ = c.center.value_or(c.kind == K::Training ? sweet + cv::Vec3d(0, 0, 80) : sweet);
  switch (c.kind) {
    case K::Ruler: {
      // The thesis's static precision test: every step_mm over +-range around the centre, one axis at a time.
      const std::string axes = c.axis == 'a' ? "xyz" : std::string(1, c.axis);
      for (char a : axes) {
        const double range = c.range_mm > 0 ? c.range_mm : (a == 'z' ? 200.0 : 400.0);
        const int n = static_cast<int>(std::floor(range / c.step_mm + 1e-9));
        for (int k = -n; k <= n; ++k) {
          cv::Vec3d p = center_;
          p[axis_index(a)] += k * c.step_mm;
          steps_.push_back(p);
        }
      }
      frames_per_step_ =
          c.frames_per_step > 0 ? c.frames_per_step : std::max(1, frames / static_cast<int>(steps_.size()));
      break;
    }
    case K::Exit: {
      // Far enough that the whole face (and its mask) is outside both views at the turning points.
      const int ax = axis_index(c.axis);
      const double half = ax == 0 ? rig.half_view_mm(center_[2]) + rig.baseline_mm() / 2.0
                                  : rig.half_view_mm(center_[2]) * rig.size().height / rig.size().width;
      amplitude_ = c.amplitude_mm > 0 ? c.amplitude_mm : half + 300.0;
      break;
    }
    case K::Csv:
      read_csv(c.csv, csv_frames_, csv_points_);
      break;
    default:
      break;
  }
}

cv::Vec3d Trajectory::at(double t) const {
  using K = TrajectoryConfig::Kind;
  switch (c_.kind) {
    case K::Static:
      return center_;
    case K::Ruler: {
      // Frame-exact steps: the position held during frames [k*n, (k+1)*n) is step k (the last one after).
      const double frame = std::floor(t * fps_ + 1e-6);
      const size_t k =
          std::min(steps_.size() - 1, static_cast<size_t>(std::max(0.0, frame) / frames_per_step_));
      return steps_[k];
    }
    case K::Sweep: {
      const double s = 0.5 * (1.0 - std::cos(kTwoPi * t / c_.period_s));
      return c_.from + s * (c_.to - c_.from);
    }
    case K::Exit: {
      cv::Vec3d p = center_;
      p[axis_index(c_.axis)] += amplitude_ * std::sin(kTwoPi * t / c_.period_s);
      return p;
    }
    case K::Csv: {
      const double frame = t * fps_;
      if (frame <= csv_frames_.front()) return csv_points_.front();
      if (frame >= csv_frames_.back()) return csv_points_.back();
      const auto it = std::upper_bound(csv_frames_.begin(), csv_frames_.end(), frame);
      const size_t i = static_cast<size_t>(it - csv_frames_.begin());
      const double a = (frame - csv_frames_[i - 1]) / (csv_frames_[i] - csv_frames_[i - 1]);
      return csv_points_[i - 1] + a * (csv_points_[i] - csv_points_[i - 1]);
    }
    case K::Training: {
      // Slow, incommensurate sways (periods of several seconds): side to side, up and down, and leaning
      // forward and back, as the thesis asks of the user during the 17 s of training.
      return center_ + cv::Vec3d(45.0 * std::sin(kTwoPi * t / 8.3), 25.0 * std::sin(kTwoPi * t / 5.9 + 0.7),
                                 60.0 * std::sin(kTwoPi * t / 11.7 + 1.9));
    }
  }
  return center_;
}

}  // namespace headtrack::sim
