#include "calib/stereo_calibration.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <stdexcept>
#include <vector>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/limits.hpp"
#include "io/yaml_file.hpp"

namespace headtrack::calib {
namespace {

namespace fs = std::filesystem;

// What is wrong with a calibration, or an empty string if nothing is. Shared by load (which names
// the file) and save (which refuses to write what it could not read back).
std::string check_matrix(const cv::Mat& m, const char* name, int rows, int cols) {
  if (m.empty()) return fmt::format("{} is missing", name);
  if (m.rows != rows || m.cols != cols) {
    return fmt::format("{} is {}x{}, expected {}x{}", name, m.rows, m.cols, rows, cols);
  }
  if (m.channels() != 1) return fmt::format("{} has {} channels, expected 1", name, m.channels());
  cv::Mat d;
  m.convertTo(d, CV_64F);
  if (!cv::checkRange(d)) return fmt::format("{} holds a value that is not finite", name);
  return {};
}

std::string check_intrinsics(const cv::Mat& K, const char* name) {
  if (auto e = check_matrix(K, name, 3, 3); !e.empty()) return e;
  cv::Mat k;
  K.convertTo(k, CV_64F);
  if (!(k.at<double>(0, 0) > 0 && k.at<double>(1, 1) > 0)) {
    return fmt::format("{} has a focal length that is not positive", name);
  }
  if (k.at<double>(2, 0) != 0 || k.at<double>(2, 1) != 0 || std::abs(k.at<double>(2, 2) - 1) > 1e-9) {
    return fmt::format("{} does not end in the row [0 0 1] of a camera matrix", name);
  }
  return {};
}

std::string check_distortion(const cv::Mat& D, const char* name) {
  if (D.empty()) return fmt::format("{} is missing", name);
  const int n = static_cast<int>(D.total());
  if ((D.rows != 1 && D.cols != 1) || (n != 4 && n != 5 && n != 8 && n != 12 && n != 14)) {
    return fmt::format("{} is {}x{}, expected 1xN with N = 4, 5, 8, 12 or 14", name, D.rows, D.cols);
  }
  if (D.channels() != 1) return fmt::format("{} has {} channels, expected 1", name, D.channels());
  cv::Mat d;
  D.convertTo(d, CV_64F);
  if (!cv::checkRange(d)) return fmt::format("{} holds a value that is not finite", name);
  return {};
}

// Values no camera has: a focal length or principal point far outside what the image size allows, a
// distortion coefficient beyond any lens model's range, a baseline of a kilometre or more. Caught here,
// so that nonsense is refused with its name rather than rectified into an image of nothing.
std::string check_plausible_intrinsics(const cv::Mat& K, const cv::Mat& D, const char* k_name,
                                       const char* d_name, cv::Size size) {
  cv::Mat k, d;
  K.convertTo(k, CV_64F);
  D.convertTo(d, CV_64F);
  const double side = std::max(size.width, size.height);
  const double fx = k.at<double>(0, 0), fy = k.at<double>(1, 1);
  const double cx = k.at<double>(0, 2), cy = k.at<double>(1, 2);
  // From a fisheye's 0.1 x the image size to a 0.5 degree telephoto's 100 x.
  if (fx < 0.1 * side || fx > 100 * side || fy < 0.1 * side || fy > 100 * side) {
    return fmt::format(
        "{} has a focal length of {:g} x {:g} px, not plausible for a {}x{} image (0.1 to 100 "
        "times its size)",
        k_name, fx, fy, size.width, size.height);
  }
  if (fx / fy > 5 || fy / fx > 5)
    return fmt::format("{} has pixels more than 5 times as wide as high", k_name);
  if (cx < -0.5 * size.width || cx > 1.5 * size.width || cy < -0.5 * size.height || cy > 1.5 * size.height) {
    return fmt::format("{} has its principal point ({:g}, {:g}) far outside the {}x{} image", k_name, cx, cy,
                       size.width, size.height);
  }
  if (k.at<double>(0, 1) != 0 && std::abs(k.at<double>(0, 1)) > fx)
    return fmt::format("{} has a skew larger than its focal length", k_name);
  for (int i = 0; i < static_cast<int>(d.total()); ++i) {
    if (std::abs(d.at<double>(i)) > 1000) {
      return fmt::format("{} coefficient {} is {:g}, beyond any lens model's range (|d| <= 1000)", d_name, i,
                         d.at<double>(i));
    }
  }
  // A lens maps rays further from the axis to points further from the principal point until they leave
  // the image; a distortion that turns back inside the image folds it (two rays on one pixel), which no
  // lens does. Checked along 8 directions out to where the rays leave the image.
  const double reach =
      2.0 * std::hypot(std::max(cx, size.width - cx) / fx, std::max(cy, size.height - cy) / fy);
  constexpr int kSteps = 256;
  std::vector<cv::Point3d> rays;
  for (int dir = 0; dir < 8; ++dir) {
    const double a = dir * CV_PI / 4;
    for (int i = 1; i <= kSteps; ++i) {
      const double r = reach * i / kSteps;
      rays.emplace_back(r * std::cos(a), r * std::sin(a), 1.0);
    }
  }
  std::vector<cv::Point2d> px;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, px);
  const double image_radius = std::hypot(std::max(cx, size.width - cx), std::max(cy, size.height - cy));
  for (int dir = 0; dir < 8; ++dir) {
    double last = 0;
    for (int i = 0; i < kSteps; ++i) {
      const cv::Point2d p = px[static_cast<size_t>(dir * kSteps + i)];
      const double dist = std::hypot(p.x - cx, p.y - cy);
      if (!std::isfinite(dist)) return fmt::format("{} maps rays inside the image to no point", d_name);
      if (last >= image_radius) break;  // the ray has left the image
      if (dist <= last)
        return fmt::format(
            "{} folds the image: rays further out land nearer the centre, inside the {}x{} image", d_name,
            size.width, size.height);
      last = dist;
    }
  }
  return {};
}

std::string check_calibration(const StereoCalibration& c) {
  if (c.image_size.width <= 0 || c.image_size.height <= 0) {
    return fmt::format("image_size {}x{} is not a positive size", c.image_size.width, c.image_size.height);
  }
  for (const auto& e :
       {check_intrinsics(c.K1, "K1"), check_distortion(c.D1, "D1"), check_intrinsics(c.K2, "K2"),
        check_distortion(c.D2, "D2"), check_matrix(c.R, "R", 3, 3)}) {
    if (!e.empty()) return e;
  }
  cv::Mat r;
  c.R.convertTo(r, CV_64F);
  // Tolerant enough for a rotation typed in with a few digits, strict enough to catch a wrong matrix.
  if (cv::norm(r * r.t(), cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF) > 1e-3 || cv::determinant(r) < 0) {
    return "R is not a rotation matrix (R * R^T is not the identity, or its determinant is not +1)";
  }
  if (c.T.total() != 3 || (c.T.rows != 1 && c.T.cols != 1)) {
    return c.T.empty() ? std::string("T is missing")
                       : fmt::format("T is {}x{}, expected 3x1", c.T.rows, c.T.cols);
  }
  if (auto e = check_matrix(c.T.reshape(1, 3), "T", 3, 1); !e.empty()) return e;
  if (cv::norm(c.T) <= 0) return "T is zero: the cameras would have no baseline";
  if (cv::norm(c.T) >= 1e6)
    return fmt::format("T is {:g} units long: not a baseline of a camera pair", cv::norm(c.T));
  for (const auto& e : {check_plausible_intrinsics(c.K1, c.D1, "K1", "D1", c.image_size),
                        check_plausible_intrinsics(c.K2, c.D2, "K2", "D2", c.image_size)}) {
    if (!e.empty()) return e;
  }
  return {};
}

// The fraction of a rectified image's pixels whose source lies inside the raw image (fixed-point map).
double inside_fraction(const cv::Mat& map_xy, cv::Size raw) {
  int64_t inside = 0;
  for (int y = 0; y < map_xy.rows; ++y) {
    const auto* p = map_xy.ptr<cv::Vec2s>(y);
    for (int x = 0; x < map_xy.cols; ++x)
      inside += p[x][0] >= 0 && p[x][0] < raw.width && p[x][1] >= 0 && p[x][1] < raw.height;
  }
  return static_cast<double>(inside) / static_cast<double>(map_xy.total());
}

cv::Mat to_double(const cv::Mat& m, int rows) {
  cv::Mat d;
  m.reshape(1, rows).convertTo(d, CV_64F);
  return d;
}

cv::Mat read_matrix(const cv::FileNode& store, const char* name, const fs::path& file) {
  const cv::FileNode node = store[name];
  if (node.empty() || node.isNone()) return {};
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    m.release();
  }
  if (m.empty()) throw io::InputError(fmt::format("{}: {} is not a matrix", file.string(), name));
  return m;
}

io::YamlFile open_store(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw io::InputError(fmt::format("{}: no such calibration file", file.string()));
  if (fs::is_directory(file, ec))
    throw io::InputError(fmt::format("{}: is a folder, not a calibration file", file.string()));
  if (::access(file.c_str(), R_OK) != 0) {
    throw io::InputError(fmt::format("{}: cannot read: {}", file.string(), std::strerror(errno)));
  }
  return io::YamlFile(file, "calibration");
}

// image_size of a file, or `fallback` when it has none; refused when malformed.
std::optional<cv::Size> read_size(const cv::FileNode& store, const fs::path& file) {
  const cv::FileNode size = store["image_size"];
  if (size.empty() || size.isNone()) return std::nullopt;
  if (!size.isSeq() || size.size() != 2 || !size[0].isInt() || !size[1].isInt()) {
    throw io::InputError(fmt::format("{}: image_size must be [width, height]", file.string()));
  }
  return cv::Size(static_cast<int>(size[0]), static_cast<int>(size[1]));
}

void to_doubles(StereoCalibration& c) {
  c.K1 = to_double(c.K1, 3);
  c.K2 = to_double(c.K2, 3);
  c.D1 = to_double(c.D1, 1);
  c.D2 = to_double(c.D2, 1);
  c.R = to_double(c.R, 3);
  c.T = to_double(c.T, 3);
}

constexpr const char* kOpencvPairHint =
    "OpenCV's stereo_calib sample names these M1 D1 M2 D2 in intrinsics.yml and R T in extrinsics.yml: "
    "pass --calib intrinsics.yml,extrinsics.yml (or headtrack calibrate import)";

}  // namespace

StereoCalibration load_calibration(const fs::path& file, std::optional<cv::Size> image_size) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw io::InputError(fmt::format("{}: no such calibration file", file.string()));
  if (fs::is_directory(file, ec))
    throw io::InputError(fmt::format("{}: is a folder, not a calibration file", file.string()));
  const io::YamlFile y(file, "calibration file");
  const cv::FileNode& root = y.root();
  if (!y.has(root, "K1") && y.has(root, "M1"))
    throw io::InputError(fmt::format("{}: K1 is missing; {}", file.string(), kOpencvPairHint));
  y.only(root, {"image_size", "K1", "D1", "K2", "D2", "R", "T", "rms", "left_rms", "right_rms", "views",
                "per_view_errors", "skipped_views"});
  StereoCalibration c;
  if (y.has(root, "image_size")) {
    c.image_size = y.frame_size(root, "image_size");
  } else if (image_size) {
    c.image_size = *image_size;
  } else {
    throw io::InputError(
        fmt::format("{}: missing 'image_size' (the size of the images it was made for)", file.string()));
  }
  c.K1 = y.matrix(root, "K1", 3, 3);
  c.D1 = y.matrix(root, "D1", 14, 14);
  c.K2 = y.matrix(root, "K2", 3, 3);
  c.D2 = y.matrix(root, "D2", 14, 14);
  c.R = y.matrix(root, "R", 3, 3);
  c.T = y.matrix(root, "T", 3, 3);
  if (auto e = check_calibration(c); !e.empty())
    throw io::InputError(fmt::format("{}: {}", file.string(), e));
  to_doubles(c);

  // The optional quality fields: read when present, refused when present and malformed.
  auto& q = c.quality;
  if (y.has(root, "rms")) q.rms_px = y.real(root, "rms", 0, 1e6);
  if (y.has(root, "left_rms")) q.left_rms_px = y.real(root, "left_rms", 0, 1e6);
  if (y.has(root, "right_rms")) q.right_rms_px = y.real(root, "right_rms", 0, 1e6);
  auto read_strings = [&](const char* name, std::vector<std::string>& out) {
    if (!y.has(root, name)) return;
    const cv::FileNode n = root[name];
    if (!n.isSeq()) y.fail(fmt::format("'{}' is not a list", name));
    int i = 0;
    for (const auto& item : n) out.push_back(y.text_value(item, fmt::format("{}[{}]", name, i++)));
  };
  read_strings("views", q.view_names);
  read_strings("skipped_views", q.skipped);
  if (y.has(root, "per_view_errors")) {
    const cv::Mat e = y.matrix(root, "per_view_errors", 100000, 2);
    if (e.cols != 2 || static_cast<size_t>(e.rows) != q.view_names.size()) {
      throw io::InputError(fmt::format("{}: per_view_errors is {}x{}, expected one row of 2 per view ({})",
                                       file.string(), e.rows, e.cols, q.view_names.size()));
    }
    q.per_view_errors = e;
  }
  return c;
}

void save_calibration(const StereoCalibration& calib, const fs::path& file) {
  if (auto e = check_calibration(calib); !e.empty()) {
    throw std::invalid_argument(fmt::format("cannot save calibration to {}: {}", file.string(), e));
  }
  cv::FileStorage store(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  store.writeComment(
      "headtrack stereo calibration: right camera from left (x_r = R x_l + T), T in board units");
  store << "image_size" << calib.image_size;
  store << "K1" << to_double(calib.K1, 3) << "D1" << to_double(calib.D1, 1);
  store << "K2" << to_double(calib.K2, 3) << "D2" << to_double(calib.D2, 1);
  store << "R" << to_double(calib.R, 3) << "T" << to_double(calib.T, 3);
  const auto& q = calib.quality;
  if (q.rms_px >= 0) store << "rms" << q.rms_px;
  if (q.left_rms_px >= 0) store << "left_rms" << q.left_rms_px;
  if (q.right_rms_px >= 0) store << "right_rms" << q.right_rms_px;
  if (!q.view_names.empty()) {
    store << "views"
          << "[";
    for (const auto& v : q.view_names) store << v;
    store << "]";
  }
  if (!q.per_view_errors.empty()) store << "per_view_errors" << q.per_view_errors;
  if (!q.skipped.empty()) {
    store << "skipped_views"
          << "[";
    for (const auto& v : q.skipped) store << v;
    store << "]";
  }
  io::write_file_atomically(file, store.releaseAndGetString());
}

StereoCalibration load_opencv_calibration(const fs::path& intrinsics, const fs::path& extrinsics,
                                          std::optional<cv::Size> image_size) {
  const io::YamlFile in_file = open_store(intrinsics);
  const io::YamlFile ex_file = open_store(extrinsics);
  const cv::FileNode& in = in_file.root();
  const cv::FileNode& ex = ex_file.root();
  StereoCalibration c;
  const auto size = read_size(in, intrinsics);
  if (size && image_size && *size != *image_size)
    throw io::InputError(fmt::format("{}: image_size {}x{}, the frames are {}x{}", intrinsics.string(),
                                     size->width, size->height, image_size->width, image_size->height));
  if (!size && !image_size)
    throw io::InputError(
        fmt::format("{}: OpenCV's calibration files hold no image size: give it (--image-size WxH), or use "
                    "the calibration "
                    "with a recording or cameras, whose frames give it",
                    intrinsics.string()));
  c.image_size = size ? *size : *image_size;
  for (const auto& [name, m] :
       {std::pair{"M1", &c.K1}, std::pair{"D1", &c.D1}, std::pair{"M2", &c.K2}, std::pair{"D2", &c.D2}}) {
    *m = read_matrix(in, name, intrinsics);
    if (m->empty()) {
      const bool swapped = !in["R"].empty() || !ex["M1"].empty();
      throw io::InputError(
          fmt::format("{}: {} is missing (OpenCV's intrinsics.yml holds M1 D1 M2 D2{})", intrinsics.string(),
                      name, swapped ? "; are intrinsics and extrinsics the other way round?" : ""));
    }
  }
  c.R = read_matrix(ex, "R", extrinsics);
  c.T = read_matrix(ex, "T", extrinsics);
  if (c.R.empty() || c.T.empty())
    throw io::InputError(fmt::format("{}: {} is missing (OpenCV's extrinsics.yml holds R T R1 R2 P1 P2 Q)",
                                     extrinsics.string(), c.R.empty() ? "R" : "T"));
  // The messages name OpenCV's fields, as the files do.
  if (auto e = check_calibration(c); !e.empty()) {
    for (const auto& [ours, theirs] : {std::pair{"K1", "M1"}, std::pair{"K2", "M2"}})
      if (e.rfind(ours, 0) == 0) e = theirs + e.substr(2);
    const bool in_extrinsics = e.rfind("R ", 0) == 0 || e.rfind("T ", 0) == 0;
    throw io::InputError(fmt::format("{}: {}", (in_extrinsics ? extrinsics : intrinsics).string(), e));
  }
  to_doubles(c);
  return c;
}

void save_opencv_calibration(const StereoCalibration& calib, const fs::path& intrinsics,
                             const fs::path& extrinsics) {
  if (auto e = check_calibration(calib); !e.empty())
    throw std::invalid_argument(fmt::format("cannot save calibration to {}: {}", intrinsics.string(), e));
  const Rectification r = rectify(calib);
  cv::FileStorage in(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  in.writeComment("headtrack stereo calibration in OpenCV's stereo_calib names (cameras 1 left, 2 right)");
  in << "M1" << to_double(calib.K1, 3) << "D1" << to_double(calib.D1, 1);
  in << "M2" << to_double(calib.K2, 3) << "D2" << to_double(calib.D2, 1);
  in << "image_size" << calib.image_size;
  cv::FileStorage ex(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  ex.writeComment(
      "right camera from left (x_r = R x_l + T), T in board units; the rectification headtrack uses");
  ex << "R" << to_double(calib.R, 3) << "T" << to_double(calib.T, 3);
  ex << "R1" << r.R1 << "R2" << r.R2 << "P1" << r.P1 << "P2" << r.P2 << "Q" << r.Q;
  io::write_file_atomically(intrinsics, in.releaseAndGetString());
  io::write_file_atomically(extrinsics, ex.releaseAndGetString());
}

StereoCalibration load_calibration_spec(const std::string& spec, std::optional<cv::Size> image_size) {
  std::error_code ec;
  const auto comma = spec.find(',');
  if (comma == std::string::npos || fs::exists(spec, ec)) return load_calibration(spec, image_size);
  const std::string a = spec.substr(0, comma), b = spec.substr(comma + 1);
  if (a.empty() || b.empty() || b.find(',') != std::string::npos)
    throw io::InputError("calibration '" + spec + "': expected FILE or INTRINSICS,EXTRINSICS");
  return load_opencv_calibration(a, b, image_size);
}

Rectification rectify(const StereoCalibration& calib) {
  if (auto e = check_calibration(calib); !e.empty()) throw std::invalid_argument("rectify: " + e);
  Rectification r;
  cv::stereoRectify(calib.K1, calib.D1, calib.K2, calib.D2, calib.image_size, calib.R, calib.T, r.R1, r.R2,
                    r.P1, r.P2, r.Q, cv::CALIB_ZERO_DISPARITY, 0, calib.image_size);
  cv::initUndistortRectifyMap(calib.K1, calib.D1, r.R1, r.P1, calib.image_size, CV_16SC2, r.map1x, r.map1y);
  cv::initUndistortRectifyMap(calib.K2, calib.D2, r.R2, r.P2, calib.image_size, CV_16SC2, r.map2x, r.map2y);
  r.focal_px = r.P1.at<double>(0, 0);
  r.baseline = cv::norm(calib.T);
  // A calibration that passes every field's check can still rectify into nothing (distortion that folds
  // the image, cameras that do not look the same way): refuse one whose rectified images would come
  // mostly from outside the cameras' views.
  if (!cv::checkRange(r.Q) || !(r.focal_px > 0)) {
    throw io::InputError("the calibration does not rectify (its rectified projection is not finite)");
  }
  for (const auto& [map, name] : {std::pair{&r.map1x, "left"}, std::pair{&r.map2x, "right"}}) {
    const double inside = inside_fraction(*map, calib.image_size);
    if (inside < 0.25) {
      throw io::InputError(fmt::format(
          "the calibration does not rectify: only {:.0f} % of the rectified {} image comes from inside the "
          "camera's view (distortion or rotation not plausible)",
          100 * inside, name));
    }
  }
  return r;
}

}  // namespace headtrack::calib
