#include "sim/background.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/frame_source.hpp"
#include "io/image_input.hpp"

namespace headtrack::sim {

namespace {

cv::Mat read_gray(const std::filesystem::path& file) {
  return io::read_image(file, cv::IMREAD_GRAYSCALE, "image");
}

}  // namespace

void composite_layer(const cv::Mat& premul, const cv::Mat& alpha, double a, double tx, double ty,
                     cv::Mat& radiance, cv::Mat* labels, uchar label) {
  composite_layer(premul, alpha, cv::Matx23d(a, 0, tx, 0, a, ty), radiance, labels, label);
}

void composite_layer(const cv::Mat& premul, const cv::Mat& alpha, const cv::Matx23d& m, cv::Mat& radiance,
                     cv::Mat* labels, uchar label) {
  // The layer's footprint: its outer pixel edges' corners mapped, one pixel of margin for the
  // interpolation.
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const double cx : {-0.5, premul.cols - 0.5}) {
    for (const double cy : {-0.5, premul.rows - 0.5}) {
      const double x = m(0, 0) * cx + m(0, 1) * cy + m(0, 2);
      const double y = m(1, 0) * cx + m(1, 1) * cy + m(1, 2);
      x0 = std::min(x0, x);
      x1 = std::max(x1, x);
      y0 = std::min(y0, y);
      y1 = std::max(y1, y);
    }
  }
  const cv::Rect box =
      cv::Rect(cv::Point(static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1),
               cv::Point(static_cast<int>(std::ceil(x1)) + 2, static_cast<int>(std::ceil(y1)) + 2)) &
      cv::Rect(0, 0, radiance.cols, radiance.rows);
  if (box.empty()) return;
  const cv::Matx23d shifted(m(0, 0), m(0, 1), m(0, 2) - box.x, m(1, 0), m(1, 1), m(1, 2) - box.y);
  cv::Mat p, al;
  cv::warpAffine(premul, p, shifted, box.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::warpAffine(alpha, al, shifted, box.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  cv::Mat dst = radiance(box);
  for (int y = 0; y < box.height; ++y) {
    float* d = dst.ptr<float>(y);
    const float* pp = p.ptr<float>(y);
    const float* aa = al.ptr<float>(y);
    uchar* l = labels != nullptr ? (*labels)(box).ptr<uchar>(y) : nullptr;
    for (int x = 0; x < box.width; ++x) {
      d[x] = pp[x] + (1.0f - aa[x]) * d[x];
      if (l != nullptr && aa[x] >= 0.5f) l[x] = label;
    }
  }
}

double nearest_depth_mm(const Background& background, const Rig& rig) {
  double dmax = 0;
  if (!background.disparity_left.empty()) cv::minMaxLoc(background.disparity_left, nullptr, &dmax);
  return dmax > 0 ? rig.baseline_mm() * rig.focal_px() / dmax : 0.0;
}

Background render_background(const BackgroundConfig& c, const Rig& rig) {
  Background bg;
  const cv::Size size = rig.size();
  switch (c.kind) {
    case BackgroundConfig::Kind::Uniform:
      for (auto& r : bg.radiance) r = cv::Mat(size, CV_32F, cv::Scalar(c.gray));
      break;
    case BackgroundConfig::Kind::Plane: {
      const cv::Mat img = read_gray(c.image);
      cv::Mat gray;
      img.convertTo(gray, CV_32F, c.gain);
      // Wide and tall enough (with a margin) to fill both views at its depth, unless a width is given.
      const double need_w = 1.1 * (2 * rig.half_view_mm(c.z_mm) + rig.baseline_mm());
      const double need_h = 1.1 * 2 * rig.half_view_mm(c.z_mm) * size.height / size.width;
      const double mm_per_px =
          c.width_mm > 0 ? c.width_mm / img.cols : std::max(need_w / img.cols, need_h / img.rows);
      const cv::Vec3d centre(rig.baseline_mm() / 2, 0, c.z_mm);
      const cv::Mat ones(img.size(), CV_32F, cv::Scalar(1));
      cv::Mat src = gray;
      const double a = rig.focal_px() * mm_per_px / c.z_mm;
      if (a < 1)
        cv::GaussianBlur(gray, src, cv::Size(), 0.4 * std::sqrt(1 / (a * a) - 1), 0, cv::BORDER_REPLICATE);
      for (int cam = 0; cam < 2; ++cam) {
        bg.radiance[static_cast<size_t>(cam)] = cv::Mat(size, CV_32F, cv::Scalar(0));
        const cv::Point2d q = rig.project(centre, cam);
        composite_layer(src, ones, a, q.x - a * (img.cols - 1) / 2.0, q.y - a * (img.rows - 1) / 2.0,
                        bg.radiance[static_cast<size_t>(cam)], nullptr, 0);
      }
      bg.disparity_left = cv::Mat(size, CV_32F, cv::Scalar(rig.disparity(c.z_mm)));
      bg.depth_mm = c.z_mm;
      break;
    }
    case BackgroundConfig::Kind::Stereo: {
      const cv::Mat left = read_gray(c.left), right = read_gray(c.right);
      const cv::Mat disp = read_gray(c.disparity);
      if (left.size() != right.size() || left.size() != disp.size()) {
        throw io::InputError(fmt::format("{}, {}, {}: the stereo pair and its disparity differ in size",
                                         c.left.string(), c.right.string(), c.disparity.string()));
      }
      // The largest centred crop with the rig's aspect ratio, unless given. Scaling it to the rig's
      // image makes the source rig the simulated one with every disparity scaled by width / crop_w.
      cv::Rect crop;
      if (c.crop) {
        crop = *c.crop;
      } else if (left.cols * size.height > left.rows * size.width) {
        const int w =
            static_cast<int>(std::lround(static_cast<double>(left.rows) * size.width / size.height));
        crop = cv::Rect((left.cols - w) / 2, 0, w, left.rows);
      } else {
        const int h =
            static_cast<int>(std::lround(static_cast<double>(left.cols) * size.height / size.width));
        crop = cv::Rect(0, (left.rows - h) / 2, left.cols, h);
      }
      if ((crop & cv::Rect(0, 0, left.cols, left.rows)) != crop || crop.empty()) {
        throw io::InputError(fmt::format("{}: crop [{}, {}, {}, {}] is not inside the {}x{} image",
                                         c.left.string(), crop.x, crop.y, crop.width, crop.height, left.cols,
                                         left.rows));
      }
      const std::array<cv::Mat, 2> src{left, right};
      for (size_t cam = 0; cam < 2; ++cam) {
        cv::Mat scaled;
        cv::resize(src[cam](crop), scaled, size, 0, 0,
                   crop.width > size.width ? cv::INTER_AREA : cv::INTER_LINEAR);
        scaled.convertTo(bg.radiance[cam], CV_32F, c.gain);
      }
      cv::Mat d;
      disp(crop).convertTo(d, CV_32F, (static_cast<double>(size.width) / crop.width) / c.disparity_scale);
      cv::resize(d, bg.disparity_left, size, 0, 0, cv::INTER_NEAREST);
      break;
    }
  }
  return bg;
}

}  // namespace headtrack::sim
