#include "calib/chessboard.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "io/frame_source.hpp"
#include "io/image_input.hpp"

namespace headtrack::calib {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool is_image(const fs::path& p) {
  static const std::set<std::string> kExt = {".png", ".jpg", ".jpeg", ".bmp",
                                             ".pgm", ".ppm", ".tif",  ".tiff"};
  return kExt.count(lower(p.extension().string())) != 0;
}

// "left_01.png" -> "_01.png" (the key pairing it with "right_01.png"), or "" if not a left/right image.
std::string side_key(const fs::path& p, const std::string& side) {
  const std::string name = p.filename().string();
  if (name.size() <= side.size() || lower(name.substr(0, side.size())) != side) return {};
  return lower(name.substr(side.size()));
}

std::string display_name(std::string key) {
  key = fs::path(key).stem().string();
  while (!key.empty() && (key.front() == '_' || key.front() == '-' || key.front() == '.'))
    key.erase(key.begin());
  return key;
}

std::vector<fs::path> images_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec) && is_image(e.path())) out.push_back(e.path());
  }
  if (ec) throw io::InputError(fmt::format("{}: cannot list the folder: {}", dir.string(), ec.message()));
  std::sort(out.begin(), out.end());
  return out;
}

// Pairs by file name from two folders (a recording's left/ and right/).
std::vector<ImagePair> pairs_from_subfolders(const fs::path& dir) {
  std::map<std::string, ImagePair> by_name;
  for (const auto& p : images_in(dir / "left")) by_name[p.filename().string()].left = p;
  for (const auto& p : images_in(dir / "right")) by_name[p.filename().string()].right = p;
  std::vector<ImagePair> out;
  for (auto& [name, pair] : by_name) {
    if (pair.right.empty())
      throw io::InputError(
          fmt::format("{}: has no partner {}", pair.left.string(), (dir / "right" / name).string()));
    if (pair.left.empty())
      throw io::InputError(
          fmt::format("{}: has no partner {}", pair.right.string(), (dir / "left" / name).string()));
    pair.name = fs::path(name).stem().string();
    out.push_back(std::move(pair));
  }
  return out;
}

std::vector<ImagePair> pairs_by_prefix(const fs::path& dir) {
  std::map<std::string, ImagePair> by_key;
  for (const auto& p : images_in(dir)) {
    if (auto k = side_key(p, "left"); !k.empty()) by_key[k].left = p;
    if (auto k = side_key(p, "right"); !k.empty()) by_key[k].right = p;
  }
  std::vector<ImagePair> out;
  for (auto& [key, pair] : by_key) {
    if (pair.right.empty()) {
      throw io::InputError(fmt::format("{}: has no right image (expected {})", pair.left.string(),
                                       (dir / ("right" + pair.left.filename().string().substr(4))).string()));
    }
    if (pair.left.empty()) {
      throw io::InputError(fmt::format("{}: has no left image (expected {})", pair.right.string(),
                                       (dir / ("left" + pair.right.filename().string().substr(5))).string()));
    }
    pair.name = display_name(key);
    if (pair.name.empty()) pair.name = pair.left.filename().string();
    out.push_back(std::move(pair));
  }
  return out;
}

double min_spacing(const std::vector<cv::Point2f>& corners, cv::Size pattern) {
  double best = 1e9;
  for (int r = 0; r < pattern.height; ++r) {
    for (int c = 0; c < pattern.width; ++c) {
      const auto& p = corners[static_cast<size_t>(r * pattern.width + c)];
      if (c + 1 < pattern.width)
        best = std::min(best, cv::norm(p - corners[static_cast<size_t>(r * pattern.width + c + 1)]));
      if (r + 1 < pattern.height)
        best = std::min(best, cv::norm(p - corners[static_cast<size_t>((r + 1) * pattern.width + c)]));
    }
  }
  return best;
}

}  // namespace

std::vector<cv::Point3f> board_points(const Board& board) {
  std::vector<cv::Point3f> pts;
  pts.reserve(static_cast<size_t>(board.inner_corners.area()));
  for (int r = 0; r < board.inner_corners.height; ++r) {
    for (int c = 0; c < board.inner_corners.width; ++c) {
      pts.emplace_back(static_cast<float>(c * board.square), static_cast<float>(r * board.square), 0.f);
    }
  }
  return pts;
}

bool find_corners(const cv::Mat& gray, cv::Size inner_corners, std::vector<cv::Point2f>& corners) {
  CV_Assert(gray.type() == CV_8UC1);
  corners.clear();
  if (!cv::findChessboardCorners(gray, inner_corners, corners,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    corners.clear();
    return false;
  }
  // The refinement window must stay inside the corner's own squares: about 0.4 of the smallest spacing
  // between neighbours, at most OpenCV's usual 11 (a 23x23 window).
  const int half = std::clamp(static_cast<int>(min_spacing(corners, inner_corners) * 0.4), 2, 11);
  cv::cornerSubPix(gray, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.001));
  return true;
}

cv::Mat read_gray(const fs::path& file) {
  std::error_code ec;
  if (!fs::exists(file, ec)) throw io::InputError(fmt::format("{}: no such file", file.string()));
  return io::read_image(file, cv::IMREAD_GRAYSCALE, "chessboard image");
}

std::vector<ImagePair> find_image_pairs(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw io::InputError(fmt::format("{}: no such folder", dir.string()));
  if (!fs::is_directory(dir, ec)) throw io::InputError(fmt::format("{}: is not a folder", dir.string()));
  std::vector<ImagePair> pairs = fs::is_directory(dir / "left", ec) && fs::is_directory(dir / "right", ec)
                                     ? pairs_from_subfolders(dir)
                                     : pairs_by_prefix(dir);
  if (pairs.empty()) {
    throw io::InputError(
        fmt::format("{}: no image pairs found (expected leftNN.png with rightNN.png, or left/ and right/ "
                    "subfolders)",
                    dir.string()));
  }
  return pairs;
}

StereoViews detect_views(const std::vector<ImagePair>& pairs, cv::Size inner_corners,
                         const Progress& progress) {
  StereoViews out;
  fs::path first;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const auto& p = pairs[i];
    const cv::Mat left = read_gray(p.left);
    const cv::Mat right = read_gray(p.right);
    if (left.size() != right.size()) {
      throw io::InputError(fmt::format("{} is {}x{} but {} is {}x{}: left and right must have one size",
                                       p.left.string(), left.cols, left.rows, p.right.string(), right.cols,
                                       right.rows));
    }
    if (out.image_size.empty()) {
      out.image_size = left.size();
      first = p.left;
    } else if (left.size() != out.image_size) {
      throw io::InputError(fmt::format("{} is {}x{} but {} is {}x{}: all pairs must have one size",
                                       p.left.string(), left.cols, left.rows, first.string(),
                                       out.image_size.width, out.image_size.height));
    }
    StereoView v;
    v.name = p.name;
    const bool found_left = find_corners(left, inner_corners, v.left);
    const bool found_right = find_corners(right, inner_corners, v.right);
    if (found_left && found_right) {
      out.views.push_back(std::move(v));
    } else {
      std::string where = !found_left && !found_right
                              ? p.left.filename().string() + " and " + p.right.filename().string()
                          : !found_left ? p.left.filename().string()
                                        : p.right.filename().string();
      out.skipped.push_back(fmt::format("{}: board {}x{} not found in {}", p.name, inner_corners.width,
                                        inner_corners.height, where));
    }
    if (progress) progress(i + 1, pairs.size(), p.name);
  }
  return out;
}

CameraFit calibrate_camera(const std::vector<std::vector<cv::Point3f>>& object_points,
                           const std::vector<std::vector<cv::Point2f>>& image_points, cv::Size image_size,
                           int flags) {
  CameraFit fit;
  cv::Mat per_view, std_intrinsics, std_extrinsics;
  fit.rms_px =
      cv::calibrateCamera(object_points, image_points, image_size, fit.K, fit.D, fit.rvecs, fit.tvecs,
                          std_intrinsics, std_extrinsics, per_view, flags,
                          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  per_view.reshape(1, 1).convertTo(per_view, CV_64F);
  fit.per_view_px.assign(per_view.begin<double>(), per_view.end<double>());
  return fit;
}

StereoCalibration calibrate_stereo(const StereoViews& views, const Board& board, size_t min_views) {
  if (views.views.size() < std::max<size_t>(min_views, 2)) {
    std::string why;
    for (const auto& s : views.skipped) why += "\n  skipped " + s;
    throw io::InputError(fmt::format("only {} usable chessboard pair(s), at least {} needed{}",
                                     views.views.size(), std::max<size_t>(min_views, 2), why));
  }
  std::vector<std::vector<cv::Point3f>> object(views.views.size(), board_points(board));
  std::vector<std::vector<cv::Point2f>> left, right;
  for (const auto& v : views.views) {
    left.push_back(v.left);
    right.push_back(v.right);
  }
  // Each camera alone first: a good start for the joint fit, and each camera's own RMS to report.
  const CameraFit l = calibrate_camera(object, left, views.image_size);
  const CameraFit r = calibrate_camera(object, right, views.image_size);

  StereoCalibration c;
  c.image_size = views.image_size;
  c.K1 = l.K.clone();
  c.D1 = l.D.clone();
  c.K2 = r.K.clone();
  c.D2 = r.D.clone();
  cv::Mat E, F, per_view;
  const double rms =
      cv::stereoCalibrate(object, left, right, c.K1, c.D1, c.K2, c.D2, c.image_size, c.R, c.T, E, F, per_view,
                          cv::CALIB_USE_INTRINSIC_GUESS,
                          cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 200, 1e-10));
  c.T = c.T.reshape(1, 3);
  c.D1 = c.D1.reshape(1, 1);
  c.D2 = c.D2.reshape(1, 1);
  auto& q = c.quality;
  q.rms_px = rms;
  q.left_rms_px = l.rms_px;
  q.right_rms_px = r.rms_px;
  per_view.convertTo(q.per_view_errors, CV_64F);
  for (const auto& v : views.views) q.view_names.push_back(v.name);
  q.skipped = views.skipped;
  return c;
}

std::vector<cv::Point3d> triangulate(const StereoCalibration& calib, const Rectification& rect,
                                     const std::vector<cv::Point2f>& left,
                                     const std::vector<cv::Point2f>& right) {
  CV_Assert(left.size() == right.size());
  if (left.empty()) return {};
  std::vector<cv::Point2d> l, r, ld, rd;
  for (const auto& p : left) ld.emplace_back(p.x, p.y);
  for (const auto& p : right) rd.emplace_back(p.x, p.y);
  cv::undistortPoints(ld, l, calib.K1, calib.D1, rect.R1, rect.P1);
  cv::undistortPoints(rd, r, calib.K2, calib.D2, rect.R2, rect.P2);
  cv::Mat h;
  cv::triangulatePoints(rect.P1, rect.P2, l, r, h);
  h.convertTo(h, CV_64F);
  std::vector<cv::Point3d> out;
  for (int i = 0; i < h.cols; ++i) {
    const double w = h.at<double>(3, i);
    out.emplace_back(h.at<double>(0, i) / w, h.at<double>(1, i) / w, h.at<double>(2, i) / w);
  }
  return out;
}

BoardCheck check_view(const StereoCalibration& calib, const Rectification& rect, const StereoView& view,
                      const Board& board) {
  const cv::Size n = board.inner_corners;
  CV_Assert(view.left.size() == static_cast<size_t>(n.area()) && view.right.size() == view.left.size());
  const auto X = triangulate(calib, rect, view.left, view.right);
  auto at = [&](int row, int col) { return X[static_cast<size_t>(row * n.width + col)]; };
  BoardCheck c;
  double sum = 0;
  auto add = [&](double d) {
    sum += d;
    c.worst_error = std::max(c.worst_error, std::abs(d - board.square) / board.square);
    ++c.distances;
  };
  for (int row = 0; row < n.height; ++row) {
    for (int col = 0; col < n.width; ++col) {
      if (col + 1 < n.width) add(cv::norm(at(row, col) - at(row, col + 1)));
      if (row + 1 < n.height) add(cv::norm(at(row, col) - at(row + 1, col)));
    }
  }
  c.mean_square = sum / c.distances;
  c.mean_error = (c.mean_square - board.square) / board.square;
  std::vector<cv::Point2f> ul, ur;
  cv::undistortPoints(view.left, ul, calib.K1, calib.D1, rect.R1, rect.P1);
  cv::undistortPoints(view.right, ur, calib.K2, calib.D2, rect.R2, rect.P2);
  for (size_t i = 0; i < ul.size(); ++i) {
    c.row_diff_px += std::abs(ul[i].y - ur[i].y) / static_cast<double>(ul.size());
    c.depth += X[i].z / static_cast<double>(X.size());
  }
  return c;
}

}  // namespace headtrack::calib
