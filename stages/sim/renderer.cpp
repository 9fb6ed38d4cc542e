#include "sim/renderer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "io/frame_source.hpp"

namespace headtrack::sim {

void antialias(const Sprite& s, double a, cv::Mat& premul, cv::Mat& alpha) {
  if (a >= 0.9) {
    premul = s.premul;
    alpha = s.alpha;
    return;
  }
  const double sigma = 0.4 * std::sqrt(1.0 / (a * a) - 1.0);
  cv::GaussianBlur(s.premul, premul, cv::Size(), sigma, 0, cv::BORDER_REPLICATE);
  cv::GaussianBlur(s.alpha, alpha, cv::Size(), sigma, 0, cv::BORDER_REPLICATE);
}

namespace {
const Scene& validated(const Scene& scene) {
  validate(scene, "scene");
  return scene;
}
}  // namespace

Renderer::Renderer(const Scene& scene)
    : scene_(validated(scene)),
      rig_(scene.rig),
      background_(render_background(scene.background, rig_)),
      sensors_{Sensor(scene.sensor, scene.rig.size, 0, scene.seed),
               Sensor(scene.sensor, scene.rig.size, 1, scene.seed)} {
  if (scene_.shading_target == ShadingTarget::None) {
    for (size_t i = 0; i < scene_.people.size(); ++i) {
      Person p{static_cast<int>(i + 1), scene_.people[i], make_appearance(scene_.people[i]),
               std::make_unique<Trajectory>(scene_.people[i].trajectory, rig_, scene_.frames)};
      people_.push_back(std::move(p));
    }
    check_in_front_of_background();
  }
}

void Renderer::check_in_front_of_background() const {
  // People are layers drawn over the background; one that went behind a background point would be drawn
  // in front of it, which the truth could not express. Refuse such a scene rather than render it wrong.
  const double nearest = nearest_depth_mm(background_, rig_);
  if (nearest <= 0) return;
  for (const Person& p : people_) {
    for (int i = 0; i < scene_.frames; ++i) {
      const double z = p.trajectory->at(i / rig_.fps())[2];
      if (z >= nearest) {
        throw io::InputError(
            fmt::format("person {} ({}): at frame {} it is {:.0f} mm away, behind the background's "
                        "nearest point ({:.0f} mm); keep people in front of the background",
                        p.id, p.config.name, i, z, nearest));
      }
    }
  }
}

Renderer::~Renderer() = default;

std::vector<std::string> Renderer::reference_notes() const {
  std::vector<std::string> notes;
  for (const Person& p : people_) notes.push_back(p.appearance->reference_note());
  return notes;
}

Renderer::Pose Renderer::pose(const Person& p, const Sprite& s, double t) const {
  // The trajectory places the sprite's anchor (its reference at t = 0); the face centre moves with the
  // sprite's own reference from there (the head motion of a video person; zero for a still crop).
  const cv::Vec3d at = p.trajectory->at(t);
  const cv::Point2d anchor = p.appearance->anchor();
  Pose pose;
  pose.face = {at[0] + (s.ref.x - anchor.x) * s.mm_per_px, at[1] + (s.ref.y - anchor.y) * s.mm_per_px, at[2]};
  pose.scale = rig_.focal_px() * s.mm_per_px / at[2];
  return pose;
}

void Renderer::compose(double t, const std::vector<const Sprite*>& sprites, std::array<cv::Mat, 2>& radiance,
                       std::array<cv::Mat, 2>* labels) {
  for (size_t cam = 0; cam < 2; ++cam) {
    background_.radiance[cam].copyTo(radiance[cam]);
    if (labels != nullptr) (*labels)[cam] = cv::Mat::zeros(rig_.size(), CV_8U);
  }
  // Back to front: the farthest first; at equal depth the lower number is in front.
  std::vector<std::pair<Pose, size_t>> order;
  for (size_t i = 0; i < people_.size(); ++i) {
    const Pose ps = pose(people_[i], *sprites[i], t);
    if (ps.face[2] > 0) order.emplace_back(ps, i);
  }
  std::sort(order.begin(), order.end(), [](const auto& a, const auto& b) {
    return a.first.face[2] != b.first.face[2] ? a.first.face[2] > b.first.face[2] : a.second > b.second;
  });
  cv::Mat premul, alpha;
  for (const auto& [ps, i] : order) {
    const Sprite& s = *sprites[i];
    antialias(s, ps.scale, premul, alpha);
    for (int cam = 0; cam < 2; ++cam) {
      const cv::Point2d q = rig_.project(ps.face, cam);
      composite_layer(premul, alpha, ps.scale, q.x - ps.scale * s.ref.x, q.y - ps.scale * s.ref.y,
                      radiance[static_cast<size_t>(cam)],
                      labels != nullptr ? &(*labels)[static_cast<size_t>(cam)] : nullptr,
                      static_cast<uchar>(people_[i].id));
    }
  }
}

int Renderer::subframes(double t, const std::vector<const Sprite*>& sprites) const {
  const double s = scene_.sensor.shutter_ms / 1000.0;
  if (s <= 0) return 1;
  // Enough sub-frames that no face moves more than half a pixel between two of them.
  double move = 0;
  for (size_t i = 0; i < people_.size(); ++i) {
    const Pose a = pose(people_[i], *sprites[i], t - s / 2), b = pose(people_[i], *sprites[i], t + s / 2);
    if (a.face[2] <= 0 || b.face[2] <= 0) continue;
    for (int cam = 0; cam < 2; ++cam) {
      const cv::Point2d d = rig_.project(a.face, cam) - rig_.project(b.face, cam);
      move = std::max(move, std::hypot(d.x, d.y));
    }
    move = std::max(move,
                    std::abs(a.scale - b.scale) * std::max(sprites[i]->premul.cols, sprites[i]->premul.rows));
  }
  return std::clamp(static_cast<int>(std::ceil(2 * move)) + 1, 1, 64);
}

void Renderer::render(int64_t frame, RenderedFrame& out) {
  const double t = static_cast<double>(frame) / rig_.fps();
  std::array<cv::Mat, 2> labels;
  out.truth.clear();
  if (scene_.shading_target != ShadingTarget::None) {
    const double level = scene_.shading_target == ShadingTarget::White ? scene_.white_level : 0.0;
    for (auto& r : radiance_) r = cv::Mat(rig_.size(), CV_32F, cv::Scalar(level));
    for (auto& l : labels) l = cv::Mat::zeros(rig_.size(), CV_8U);
  } else {
    // A video person shows the video frame of time t during the whole exposure.
    std::vector<const Sprite*> sprites;
    for (Person& p : people_) sprites.push_back(&p.appearance->sample(t));
    compose(t, sprites, radiance_, &labels);
    const int n = subframes(t, sprites);
    if (n > 1) {
      const double s = scene_.sensor.shutter_ms / 1000.0;
      for (auto& a : accum_) a = cv::Mat::zeros(rig_.size(), CV_32F);
      for (int k = 0; k < n; ++k) {
        compose(t - s / 2 + (k + 0.5) * s / n, sprites, radiance_, nullptr);
        for (size_t cam = 0; cam < 2; ++cam) accum_[cam] += radiance_[cam];
      }
      for (size_t cam = 0; cam < 2; ++cam) radiance_[cam] = accum_[cam] / n;
    }
    for (size_t i = 0; i < people_.size(); ++i) {
      const Person& p = people_[i];
      const Pose ps = pose(p, *sprites[i], t);
      TruthRow r;
      r.frame = frame;
      r.time_s = t;
      r.person = p.id;
      r.name = p.config.name;
      r.position_mm = ps.face;
      r.face_px = sprites[i]->face_px * ps.scale;
      if (ps.face[2] > 0) {
        r.left = rig_.project(ps.face, 0);
        r.right = rig_.project(ps.face, 1);
        r.disparity = rig_.disparity(ps.face[2]);
      }
      for (int cam = 0; cam < 2; ++cam) {
        const cv::Point2d c = cam == 0 ? r.left : r.right;
        const cv::Mat& l = labels[static_cast<size_t>(cam)];
        bool vis = false;
        double frac = 0;
        if (ps.face[2] > 0) {
          if (rig_.inside(c)) {
            vis = l.at<uchar>(static_cast<int>(std::lround(c.y)), static_cast<int>(std::lround(c.x))) == p.id;
          }
          // The face box's pixels (centres inside it) that are in the image and show this person.
          const int x0 = static_cast<int>(std::ceil(c.x - r.face_px.width / 2)),
                    x1 = static_cast<int>(std::floor(c.x + r.face_px.width / 2));
          const int y0 = static_cast<int>(std::ceil(c.y - r.face_px.height / 2)),
                    y1 = static_cast<int>(std::floor(c.y + r.face_px.height / 2));
          const double total = std::max(1, x1 - x0 + 1) * std::max(1, y1 - y0 + 1);
          const cv::Rect box =
              cv::Rect(cv::Point(x0, y0), cv::Point(x1 + 1, y1 + 1)) & cv::Rect(0, 0, l.cols, l.rows);
          if (!box.empty()) frac = cv::countNonZero(l(box) == p.id) / total;
        }
        (cam == 0 ? r.visible_left : r.visible_right) = vis;
        (cam == 0 ? r.fraction_left : r.fraction_right) = frac;
      }
      r.visible = r.visible_left && r.visible_right;
      out.truth.push_back(std::move(r));
    }
  }
  sensors_[0].apply(radiance_[0], frame, out.left);
  sensors_[1].apply(radiance_[1], frame, out.right);
  out.label_left = labels[0];
  out.label_right = labels[1];
}

}  // namespace headtrack::sim
