#include "engine/view/scene.hpp"

#include <fmt/format.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <vector>

namespace headtrack::engine::view {

namespace {

std::string num(double v) {
  return std::isfinite(v) ? fmt::format("{:.6g}", v) : "null";
}

std::string rect_json(const std::optional<cv::Rect2d>& r) {
  if (!r) return "null";
  return fmt::format("[{},{},{},{}]", num(r->x), num(r->y), num(r->width), num(r->height));
}

std::string point3_json(const cv::Point3d& p) {
  return fmt::format("[{},{},{}]", num(p.x), num(p.y), num(p.z));
}

}  // namespace

std::shared_ptr<const std::string> encode_jpeg(const cv::Mat& image, int quality) {
  if (image.empty()) return nullptr;
  std::vector<uchar> bytes;
  if (!cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) return nullptr;
  return std::make_shared<const std::string>(bytes.begin(), bytes.end());
}

std::shared_ptr<const std::string> encode_bmp(const cv::Mat& image) {
  if (image.empty()) return nullptr;
  std::vector<uchar> bytes;
  if (!cv::imencode(".bmp", image, bytes)) return nullptr;
  return std::make_shared<const std::string>(bytes.begin(), bytes.end());
}

std::shared_ptr<const std::string> encode_image(const cv::Mat& image, ImageFormat format, int quality) {
  return format == ImageFormat::kBmp ? encode_bmp(image) : encode_jpeg(image, quality);
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
    } else {
      out += c;
    }
  }
  return out + "\"";
}

SceneInfo scene_info(const track::Rig& rig, const track::TrackerConfig& config, cv::Size face,
                     cv::Size image) {
  SceneInfo s;
  s.image = image;
  s.face = face;
  const auto& r = rig.rectification;
  s.focal_px = r.focal_px;
  s.baseline_mm = r.baseline;
  s.cx = image.width / 2.0;
  s.cy = image.height / 2.0;
  if (r.Q.rows == 4 && r.Q.cols == 4 && r.Q.type() == CV_64F) {
    s.cx = -r.Q.at<double>(0, 3);
    s.cy = -r.Q.at<double>(1, 3);
  }
  s.min_depth_mm = config.min_depth_mm;
  s.max_depth_mm = config.max_depth_mm;
  s.recognition_threshold = config.recognition_threshold;
  s.detection_threshold = config.detection_threshold;
  return s;
}

std::string info_json(const SceneInfo& s) {
  return fmt::format(
      "{{\"mode\":{},\"source\":{},\"user\":{},\"image\":[{},{}],\"face\":[{},{}],"
      "\"rig\":{{\"focal_px\":{},\"cx\":{},\"cy\":{},\"baseline_mm\":{},\"min_depth_mm\":{},"
      "\"max_depth_mm\":{}}},\"thresholds\":{{\"recognition\":{},\"detection\":{}}},\"cameras\":{},"
      "\"fps\":{},\"frames\":{},\"truth\":{},\"poses\":{}}}",
      json_string(s.mode), json_string(s.source), json_string(s.user), s.image.width, s.image.height,
      s.face.width, s.face.height, num(s.focal_px), num(s.cx), num(s.cy), num(s.baseline_mm),
      num(s.min_depth_mm), num(s.max_depth_mm), num(s.recognition_threshold), num(s.detection_threshold),
      s.cameras, num(s.fps), s.frames, s.truth, s.poses);
}

Windows windows_of(const track::Pose& p, const track::Pose* previous, const track::Pose* before) {
  Windows w;
  if (p.located && p.window.area() > 0) {
    const double fw = p.window.width, fh = p.window.height;
    w.face = cv::Rect2d(p.centre.x - fw / 2, p.centre.y - fh / 2, fw, fh);
    if (p.valid) {
      // The partner lies along the same rows: x_right = x_left - disparity.
      const double dx = p.side == Side::kLeft ? -p.disparity : p.disparity;
      w.partner = cv::Rect2d(w.face->x + dx, w.face->y, fw, fh);
    }
  }
  if (p.mode == headtrack::Mode::kTrack && previous != nullptr && previous->located &&
      previous->side == p.side) {
    cv::Point2d c = previous->centre;
    if (before != nullptr && before->located && before->side == p.side &&
        before->mode == headtrack::Mode::kTrack)
      c += previous->centre - before->centre;
    const double sw = 2.0 * previous->window.width, sh = 2.0 * previous->window.height;
    w.search = cv::Rect2d(c.x - sw / 2, c.y - sh / 2, sw, sh);
  }
  return w;
}

std::string pose_json_members(const track::Pose& p, const Windows& w) {
  return fmt::format(
      "\"frame\":{},\"mode\":{},\"side\":{},\"located\":{},\"valid\":{},\"confidence\":{},\"level\":{},"
      "\"centre\":[{},{}],\"window\":[{},{}],\"disparity\":{},\"stereo\":{},\"position\":{},\"raw\":{},"
      "\"face_box\":{},\"partner_box\":{},\"search_box\":{}",
      p.frame_id, json_string(to_string(p.mode)), json_string(to_string(p.side)), p.located, p.valid,
      num(p.confidence), p.level, num(p.centre.x), num(p.centre.y), p.window.width, p.window.height,
      num(p.disparity), json_string(stereo::to_string(p.stereo)),
      p.valid ? point3_json(p.smoothed_mm) : "null", p.valid ? point3_json(p.raw_mm) : "null",
      rect_json(w.face), rect_json(w.partner), rect_json(w.search));
}

}  // namespace headtrack::engine::view
