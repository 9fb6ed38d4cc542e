// Where a person's face centre is at each time, in rig coordinates (mm). See scene.hpp for the kinds.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "sim/rig.hpp"
#include "sim/scene.hpp"

namespace headtrack::sim {

class Trajectory {
 public:
  // `frames` and the rig fix the defaults (steps per frame count, the sweet spot, the view size).
  // Throws io::InputError naming the CSV file if it cannot be read.
  Trajectory(const TrajectoryConfig& config, const Rig& rig, int frames);

  // Position at time t (s) of frame `frame` (t = frame / fps; motion blur asks between frames).
  cv::Vec3d at(double t) const;

 private:
  TrajectoryConfig c_;
  double fps_;
  cv::Vec3d center_;
  double amplitude_ = 0;               // Exit
  std::vector<cv::Vec3d> steps_;       // Ruler
  int frames_per_step_ = 1;            // Ruler
  std::vector<double> csv_frames_;     // Csv
  std::vector<cv::Vec3d> csv_points_;  // Csv
};

}  // namespace headtrack::sim
