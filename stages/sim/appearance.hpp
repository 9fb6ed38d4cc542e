// What a person looks like at time t: a gray image with its alpha on the person's plane, and where in
// that image the person's reference point (the face centre) is.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "sim/scene.hpp"

namespace headtrack::sim {

struct Sprite {
  cv::Mat premul;        // CV_32FC1: gray * alpha, radiance 0..255
  cv::Mat alpha;         // CV_32FC1: 0..1
  cv::Point2d ref;       // the face centre in sprite pixels (integer = pixel centre)
  double mm_per_px = 1;  // size of one sprite pixel on the person's plane
  cv::Size2d face_px;    // the face box in sprite pixels (width, height)
};

class Appearance {
 public:
  virtual ~Appearance() = default;
  // The sprite shown at time t (s). The reference stays valid until the next call.
  virtual const Sprite& sample(double t) = 0;
  // The sprite's reference point at t = 0: where the trajectory places the person's plane.
  virtual cv::Point2d anchor() const = 0;
  // How truth.csv's x, y reference point is defined for this person, and how accurate it is.
  virtual std::string reference_note() const = 0;
};

// A still face crop ("dummy head"): the image inside a soft ellipse around the face rectangle, whose
// centre is the exact face centre. Throws io::InputError naming the file if it cannot be read or the
// rectangle is not inside it.
class FaceCrop final : public Appearance {
 public:
  explicit FaceCrop(const PersonConfig& config);
  // The same from an image in memory (CV_8UC1; config.image is not read, only named in errors).
  FaceCrop(const cv::Mat& image, const PersonConfig& config);
  const Sprite& sample(double) override { return sprite_; }
  cv::Point2d anchor() const override { return sprite_.ref; }
  std::string reference_note() const override;
  const cv::Mat& face() const { return face_; }  // the rectangle's pixels (CV_8UC1), for tests

 private:
  Sprite sprite_;
  cv::Mat face_;
};

// A person cut out of a blue-screen video by chroma key, frame by frame (decoded in order, re-opened
// only if asked for an earlier frame). Throws io::InputError naming the file if it cannot be read.
class VideoPerson final : public Appearance {
 public:
  explicit VideoPerson(const PersonConfig& config);
  const Sprite& sample(double t) override;
  cv::Point2d anchor() const override { return anchor_; }
  std::string reference_note() const override;

 private:
  void open();
  void decode(int index);

  PersonConfig c_;
  cv::VideoCapture cap_;
  double video_fps_ = 25;
  int frame_count_ = 0;
  int next_index_ = 0;     // what cap_ reads next
  int sprite_index_ = -1;  // what sprite_ holds
  cv::Mat bgr_;
  Sprite sprite_;
  cv::Point2d anchor_;
};

std::unique_ptr<Appearance> make_appearance(const PersonConfig& config);

// The head reference of a person mask (CV_8UC1, 255 = person): W = the median width of the silhouette's
// rows 0.3..0.9 W below the top of the head, x = their median centre + offset.x W, y = head top +
// offset.y W. Exposed for tests.
struct HeadReference {
  cv::Point2d centre;
  double head_width = 0;
  bool found = false;
};
HeadReference head_reference(const cv::Mat& mask, cv::Point2d offset);

}  // namespace headtrack::sim
