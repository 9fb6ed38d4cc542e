#include "face_scenes.hpp"

#include <algorithm>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "scan/window_scorer.hpp"

namespace headtrack::test {

namespace {

// The face in ORL coordinates: the 60x80 window around (46, 58); the pasted head is the ellipse of
// semi-axes 38 x 50 around (46, 56), which takes in the hair and the jaw, so the face window sees only
// the face and the scene's texture begins just outside it.
constexpr double kOrlCx = 46, kOrlCy = 58;

cv::Mat orl_mask() {
  cv::Mat m(112, 92, CV_32FC1, cv::Scalar(0));
  cv::ellipse(m, cv::Point(46, 56), cv::Size(44, 55), 0, 0, 360, cv::Scalar(1), cv::FILLED, cv::LINE_AA);
  return m;
}

void blend(cv::Mat& dst, const cv::Mat& src, const cv::Mat& alpha, double gain) {
  for (int y = 0; y < dst.rows; ++y) {
    uint8_t* d = dst.ptr(y);
    const float* s = src.ptr<float>(y);
    const float* a = alpha.ptr<float>(y);
    for (int x = 0; x < dst.cols; ++x) {
      if (a[x] <= 0.f) continue;
      const double v = (1.0 - a[x]) * d[x] + a[x] * gain * s[x];
      d[x] = cv::saturate_cast<uint8_t>(v);
    }
  }
}

void paste(cv::Mat& dst, const cv::Mat& src, const cv::Mat& mask, const cv::Mat& affine, double gain) {
  cv::Mat srcf, warped, alpha;
  src.convertTo(srcf, CV_32F);
  cv::warpAffine(srcf, warped, affine, dst.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::warpAffine(mask, alpha, affine, dst.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  blend(dst, warped, alpha, gain);
}

}  // namespace

std::optional<FaceData> load_face_data(const std::filesystem::path& data) {
  FaceData d;
  const auto orl = data / "faces" / "orl";
  for (int s = 1; s <= 40; ++s) {
    std::array<cv::Mat, 10> views;
    for (int v = 1; v <= 10; ++v) {
      views[v - 1] = cv::imread((orl / ("s" + std::to_string(s)) / (std::to_string(v) + ".pgm")).string(),
                                cv::IMREAD_GRAYSCALE);
      if (views[v - 1].empty()) return std::nullopt;
    }
    d.orl.push_back(views);
  }
  // pgm_derived holds the 200 LFW crops: face_000..099 are faces, nonface_100..199 are not.
  const auto lfw = data / "faces" / "lfw_subset" / "pgm_derived";
  std::vector<std::filesystem::path> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(lfw, ec)) {
    if (e.path().filename().string().rfind("face_", 0) == 0) names.push_back(e.path());
  }
  std::sort(names.begin(), names.end());
  for (size_t i = 0; i < names.size(); ++i) {
    cv::Mat m = cv::imread(names[i].string(), cv::IMREAD_GRAYSCALE);
    if (!m.empty()) d.lfw.push_back(m);
  }
  if (d.lfw.empty()) return std::nullopt;
  for (const char* name : {"tsukuba", "venus", "cones", "teddy"}) {
    cv::Mat m = cv::imread((data / "stereo" / "middlebury2001_2003" / name / "im2.png").string(),
                           cv::IMREAD_GRAYSCALE);
    if (m.empty()) return std::nullopt;
    d.backgrounds.push_back(m);
  }
  return d;
}

void paste_orl(cv::Mat& dst, const cv::Mat& view, cv::Point2d centre, double scale, double gain) {
  static const cv::Mat mask = orl_mask();
  const cv::Mat affine =
      (cv::Mat_<double>(2, 3) << scale, 0, centre.x - scale * kOrlCx, 0, scale, centre.y - scale * kOrlCy);
  paste(dst, view, mask, affine, gain);
}

void paste_lfw(cv::Mat& dst, const cv::Mat& crop, cv::Point2d centre, double gain) {
  // The crop is the face from brows to chin; stretch it over the face window.
  cv::Mat mask(crop.size(), CV_32FC1, cv::Scalar(0));
  const cv::Point c(crop.cols / 2, crop.rows / 2);
  cv::ellipse(mask, c, cv::Size(crop.cols / 2, crop.rows / 2), 0, 0, 360, cv::Scalar(1), cv::FILLED,
              cv::LINE_AA);
  const double sx = kFaceW * 1.1 / crop.cols;
  const double sy = kFaceH * 1.0 / crop.rows;
  const cv::Mat affine = (cv::Mat_<double>(2, 3) << sx, 0, centre.x - sx * crop.cols / 2.0, 0, sy,
                          centre.y - sy * crop.rows / 2.0);
  paste(dst, crop, mask, affine, gain);
}

net::SomBank training_set(const FaceData& data, int subject, const std::vector<int>& views,
                          std::mt19937_64& rng, size_t frames) {
  std::uniform_real_distribution<double> shift(-1.0, 1.0), scale(0.97, 1.03), gain(0.95, 1.05);
  scan::WindowScorer scorer(kFaceW, kFaceH);
  net::SomBank set(kFaceW, kFaceH, frames);
  std::vector<uint8_t> v(set.length());
  cv::Mat canvas(96, 96, CV_8UC1);
  const cv::Point centre(48, 48);
  for (size_t f = 0; f < frames; ++f) {
    const int view = views[f * views.size() / frames];
    canvas.setTo(cv::Scalar(128));
    paste_orl(canvas, data.orl[static_cast<size_t>(subject)][static_cast<size_t>(view)],
              {centre.x + shift(rng), centre.y + shift(rng)}, kFaceScale * scale(rng), gain(rng));
    scorer.gather(canvas, centre, v.data());
    set.push_back(v.data());
  }
  return set;
}

cv::Mat background_crop(const FaceData& data, cv::Size size, std::mt19937_64& rng) {
  const cv::Mat& bg = data.backgrounds[rng() % data.backgrounds.size()];
  const int x = static_cast<int>(rng() % static_cast<uint64_t>(bg.cols - size.width + 1));
  const int y = static_cast<int>(rng() % static_cast<uint64_t>(bg.rows - size.height + 1));
  return bg(cv::Rect(x, y, size.width, size.height)).clone();
}

void add_noise(cv::Mat& img, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, sigma);
  for (int y = 0; y < img.rows; ++y) {
    uint8_t* p = img.ptr(y);
    for (int x = 0; x < img.cols; ++x) p[x] = cv::saturate_cast<uint8_t>(p[x] + n(rng));
  }
}

}  // namespace headtrack::test
