// Renders frame i of a scene: the left and right 8-bit images, the label maps (0 background, k person k)
// and one truth row per person. Independent of files: the recording is written by simulation.hpp.
//
// How: each person is a fronto-parallel plane at the depth of its face centre, so its image in each
// camera is its sprite scaled by f * mm_per_px / z and shifted to the projection of the face centre;
// layers are composited back to front (the farthest first) over the background, and a pixel's label
// is the frontmost layer with alpha >= 0.5 there. With a shutter time the radiance is averaged over
// sub-frames within [t - s/2, t + s/2]; labels and truth are those of time t.
#pragma once

#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "sim/appearance.hpp"
#include "sim/background.hpp"
#include "sim/rig.hpp"
#include "sim/scene.hpp"
#include "sim/sensor.hpp"
#include "sim/trajectory.hpp"

namespace headtrack::sim {

struct TruthRow {
  int64_t frame = 0;
  double time_s = 0;
  int person = 0;  // 1, 2, ... = its label
  std::string name;
  bool visible = false;       // visible_left && visible_right
  cv::Vec3d position_mm;      // face centre, rig coordinates
  cv::Point2d left, right;    // face centre in each image
  cv::Size2d face_px;         // face box size (the same in both images: the plane is fronto-parallel)
  double disparity = 0;       // left.x - right.x = baseline * f / z
  bool visible_left = false;  // the face centre is inside the image and that pixel is labelled this person
  bool visible_right = false;
  double fraction_left = 0;  // share of the face box that is inside the image and labelled this person
  double fraction_right = 0;
};

struct RenderedFrame {
  cv::Mat left, right;              // CV_8UC1
  cv::Mat label_left, label_right;  // CV_8UC1
  std::vector<TruthRow> truth;      // one per person, by person number
};

// A sprite to be drawn scaled by `a`: low-passed first when a < 0.9 so that it does not alias (bilinear
// sampling alone would); the blur is symmetric, so it moves no centre. Otherwise the sprite's own images.
void antialias(const Sprite& s, double a, cv::Mat& premul, cv::Mat& alpha);

class Renderer {
 public:
  // Loads every image and video of the scene; throws io::InputError naming the file on bad input.
  explicit Renderer(const Scene& scene);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  void render(int64_t frame, RenderedFrame& out);

  const Rig& rig() const { return rig_; }
  const Scene& scene() const { return scene_; }
  const Background& background() const { return background_; }
  const Sensor& sensor(int cam) const { return sensors_[static_cast<size_t>(cam)]; }
  // One line per person: how its x, y reference point is defined and how accurate it is.
  std::vector<std::string> reference_notes() const;
  // The appearance of person k (1-based), for tests.
  Appearance& appearance(int person) { return *people_[static_cast<size_t>(person - 1)].appearance; }

 private:
  struct Person {
    int id;
    PersonConfig config;
    std::unique_ptr<Appearance> appearance;
    std::unique_ptr<Trajectory> trajectory;
  };
  struct Pose {        // a person at one instant
    cv::Vec3d face;    // face centre, mm
    double scale = 1;  // image px per sprite px
  };
  Pose pose(const Person& p, const Sprite& s, double t) const;
  void check_in_front_of_background() const;
  // Composites all people at time t over the background into radiance (and labels, if not null).
  void compose(double t, const std::vector<const Sprite*>& sprites, std::array<cv::Mat, 2>& radiance,
               std::array<cv::Mat, 2>* labels);
  int subframes(double t, const std::vector<const Sprite*>& sprites) const;

  Scene scene_;
  Rig rig_;
  Background background_;
  std::array<Sensor, 2> sensors_;
  std::vector<Person> people_;
  std::array<cv::Mat, 2> radiance_, accum_;
};

}  // namespace headtrack::sim
