// Chessboard pairs rendered through a known stereo rig (pinhole cameras, without distortion unless the
// rig is given some: SyntheticRig::with_distortion), so a calibration can be checked against exact
// geometry without any third-party data.
#pragma once

#include <cmath>
#include <filesystem>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "calib/stereo_calibration.hpp"

namespace headtrack::test {

struct SyntheticRig {
  cv::Size image_size{640, 480};
  cv::Size inner_corners{9, 6};
  double square = 25;  // mm
  calib::StereoCalibration truth;

  SyntheticRig() {
    truth.image_size = image_size;
    truth.K1 = (cv::Mat_<double>(3, 3) << 600, 0, 322, 0, 600, 238, 0, 0, 1);
    truth.K2 = (cv::Mat_<double>(3, 3) << 610, 0, 316, 0, 610, 243, 0, 0, 1);
    truth.D1 = cv::Mat::zeros(1, 5, CV_64F);
    truth.D2 = cv::Mat::zeros(1, 5, CV_64F);
    cv::Rodrigues(cv::Vec3d(0.005, -0.03, 0.004), truth.R);
    truth.T = (cv::Mat_<double>(3, 1) << -100, 1.5, 0.8);
  }

  // The same rig with lens distortion (k1 k2 p1 p2 k3) in both cameras, of a wide-angle webcam's size:
  // 15-19 px at the corners of the 640x480 images, a few pixels where the boards are.
  static SyntheticRig with_distortion() {
    SyntheticRig rig;
    rig.truth.D1 = (cv::Mat_<double>(1, 5) << -0.12, 0.06, 0.0012, -0.0008, 0);
    rig.truth.D2 = (cv::Mat_<double>(1, 5) << -0.09, 0.03, -0.0006, 0.0010, 0);
    return rig;
  }

  // The board seen by one camera (K, D, and the board's pose in that camera: x_cam = Rb x_board + tb).
  cv::Mat render(const cv::Mat& K, const cv::Mat& D, const cv::Mat& Rb, const cv::Mat& tb) const {
    // Board texture: (cols+1) x (rows+1) squares and a one-square white margin, 4 texture pixels per mm.
    const double ppmm = 4;
    const int sq = static_cast<int>(square * ppmm);
    const int nx = inner_corners.width + 1, ny = inner_corners.height + 1;
    cv::Mat tex((ny + 2) * sq, (nx + 2) * sq, CV_8UC1, cv::Scalar(235));
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        if ((i + j) % 2 == 0)
          cv::rectangle(tex, cv::Rect((i + 1) * sq, (j + 1) * sq, sq, sq), cv::Scalar(20), cv::FILLED);
      }
    }
    // Texture pixel (u, v) is board point ((u / ppmm) - 2 squares, (v / ppmm) - 2 squares): the first
    // inner corner at the origin.
    const cv::Mat S = (cv::Mat_<double>(3, 3) << 1 / ppmm, 0, -2 * square, 0, 1 / ppmm, -2 * square, 0, 0, 1);
    cv::Mat P(3, 3, CV_64F);
    Rb.col(0).copyTo(P.col(0));
    Rb.col(1).copyTo(P.col(1));
    tb.copyTo(P.col(2));
    const cv::Mat H = K * P * S;
    cv::Mat blurred, out;
    cv::GaussianBlur(tex, blurred, cv::Size(0, 0), ppmm * 0.5);  // against aliasing when shrinking
    if (cv::countNonZero(D) == 0) {
      cv::warpPerspective(blurred, out, H, image_size, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                          cv::Scalar(128));
      return out;
    }
    // With distortion: each image pixel is undistorted (to the pinhole pixel it images), then mapped to
    // the texture by the inverse of H.
    std::vector<cv::Point2f> pixels, ideal;
    for (int y = 0; y < image_size.height; ++y)
      for (int x = 0; x < image_size.width; ++x)
        pixels.emplace_back(static_cast<float>(x), static_cast<float>(y));
    cv::undistortPoints(pixels, ideal, K, D, cv::noArray(), K,
                        cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-10));
    std::vector<cv::Point2f> texture;
    cv::perspectiveTransform(ideal, texture, H.inv());
    cv::Mat map = cv::Mat(texture).reshape(2, image_size.height);
    cv::remap(blurred, out, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
    return out;
  }

  // Board poses that a person would hold in front of the rig: the board's centre 450 to 610 mm away,
  // between the two cameras, tilted both ways (rotation vector, centre in the left camera's frame).
  static std::vector<std::pair<cv::Vec3d, cv::Vec3d>> poses(int n) {
    std::vector<std::pair<cv::Vec3d, cv::Vec3d>> out;
    for (int i = 0; i < n; ++i) {
      const double a = 0.35 * std::sin(1.7 * i + 0.3), b = 0.35 * std::cos(1.1 * i + 0.5),
                   c = 0.2 * std::sin(0.9 * i);
      const double z = 450 + 40 * (i % 5);
      out.push_back({cv::Vec3d(a, b, c), cv::Vec3d(50 + 15 * std::sin(1.3 * i), 10 * std::cos(0.7 * i), z)});
    }
    return out;
  }

  // Writes leftNN.png / rightNN.png for `n` poses into dir.
  void write_pairs(const std::filesystem::path& dir, int n, int first = 1) const {
    const auto ps = poses(n);
    for (int i = 0; i < n; ++i) {
      cv::Mat Rb;
      cv::Rodrigues(ps[static_cast<size_t>(i)].first, Rb);
      const cv::Mat centre = (cv::Mat_<double>(3, 1) << square * (inner_corners.width - 1) / 2,
                              square * (inner_corners.height - 1) / 2, 0);
      const cv::Mat tb = cv::Mat(ps[static_cast<size_t>(i)].second) - Rb * centre;
      const cv::Mat Rr = truth.R * Rb, tr = truth.R * tb + truth.T;
      char name[32];
      std::snprintf(name, sizeof name, "%02d.png", first + i);
      cv::imwrite((dir / (std::string("left") + name)).string(), render(truth.K1, truth.D1, Rb, tb));
      cv::imwrite((dir / (std::string("right") + name)).string(), render(truth.K2, truth.D2, Rr, tr));
    }
  }
};

}  // namespace headtrack::test
