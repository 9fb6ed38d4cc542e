// The window-only front end (issue 19) part by part: any area of a pyramid level, of a rectified
// image or of a shading-corrected one is what the whole-image stage gives there, bit for bit
// (cv::resize, cv::remap and the shading kernel), and a window-only frame's require() fills in what
// was not computed with the full front end's values, at every kernel level the machine has.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "headtrack/kernels/cpu.hpp"
#include "headtrack/kernels/kernels.hpp"
#include "pyramid/pyramid.hpp"
#include "rectify/rectifier.hpp"
#include "shading/shading_correction.hpp"
#include "track/front_end.hpp"

namespace headtrack::track {
namespace {

// A random rectangle inside `size` (at least 1 x 1).
cv::Rect random_rect(cv::RNG& rng, cv::Size size) {
  const int x = rng.uniform(0, size.width), y = rng.uniform(0, size.height);
  return {x, y, rng.uniform(1, size.width - x + 1), rng.uniform(1, size.height - y + 1)};
}

cv::Mat noise(cv::RNG& rng, cv::Size size) {
  cv::Mat m(size, CV_8UC1);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

TEST(WindowFrontEnd, AnyAreaOfAReducedLevelIsWhatCvResizeGives) {
  cv::RNG rng(19);
  for (const cv::Size base :
       {cv::Size(320, 240), cv::Size(640, 480), cv::Size(321, 241), cv::Size(37, 29), cv::Size(1280, 720)}) {
    const pyramid::Pyramid pyr(pyramid::PyramidConfig{base, 1.2, 2});
    const cv::Mat image = noise(rng, base);
    std::array<cv::Mat, 2> whole;
    pyr.process(image, whole);
    for (int t = 0; t < 40; ++t) {
      for (int lv = 1; lv <= 2; ++lv) {
        const cv::Mat& src = lv == 1 ? image : whole[0];
        const cv::Rect r = random_rect(rng, pyr.size(lv));
        cv::Mat out(pyr.size(lv), CV_8UC1, cv::Scalar(7));
        pyr.reduce_area(src, out, lv, r);
        ASSERT_EQ(cv::norm(out(r), whole[static_cast<size_t>(lv - 1)](r), cv::NORM_INF), 0)
            << base << " level " << lv << " " << r;
        // It reads only its source area: the rest of the source may be anything.
        cv::Mat partial(src.size(), CV_8UC1, cv::Scalar(255));
        const cv::Rect s = pyr.source_area(r, lv);
        src(s).copyTo(partial(s));
        cv::Mat out2;
        pyr.reduce_area(partial, out2, lv, r);
        ASSERT_EQ(cv::norm(out2(r), whole[static_cast<size_t>(lv - 1)](r), cv::NORM_INF), 0) << r;
      }
    }
  }
}

struct Rig {
  cv::Mat black, white;
  rectify::Rectifier rect;
};

Rig make_rig(cv::RNG& rng, cv::Size size) {
  const double f = size.width * 1.1;
  const cv::Mat k =
      (cv::Mat_<double>(3, 3) << f, 0, size.width / 2.0 + 3, 0, f, size.height / 2.0 - 2, 0, 0, 1);
  const cv::Mat d = (cv::Mat_<double>(1, 5) << -0.2, 0.05, 0.001, -0.001, 0);
  cv::Mat r;
  cv::Rodrigues(cv::Vec3d(0.02, -0.03, 0.01), r);
  cv::Mat black(size, CV_8UC1), white(size, CV_8UC1);
  rng.fill(black, cv::RNG::UNIFORM, 0, 30);
  rng.fill(white, cv::RNG::UNIFORM, 150, 256);
  return {black, white, rectify::Rectifier::from_camera(k, d, r, k, size)};
}

TEST(WindowFrontEnd, AnyAreaOfARectifiedOrShadedImageIsWhatTheWholeImageGives) {
  cv::RNG rng(20);
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 480)}) {
    const Rig rig = make_rig(rng, size);
    const cv::Mat raw = noise(rng, size);
    cv::Mat whole;
    rig.rect.process(raw, whole);
    for (const kernels::CpuLevel level : kernels::kAllLevels) {
      const shading::ShadingCorrection shade(rig.black, rig.white, 230.0, kernels::table_for(level));
      cv::Mat shaded;
      shade.apply(raw, shaded);
      for (int t = 0; t < 40; ++t) {
        const cv::Rect r = random_rect(rng, size);
        cv::Mat out(size, CV_8UC1, cv::Scalar(7));
        shade.apply_area(raw, out, r);
        ASSERT_EQ(cv::norm(out(r), shaded(r), cv::NORM_INF), 0) << r;
        cv::Mat src(size, CV_8UC1, cv::Scalar(255));
        const cv::Rect s = rig.rect.source_area(r);
        if (!s.empty()) raw(s).copyTo(src(s));  // empty: every source outside the raw image
        cv::Mat rect(size, CV_8UC1, cv::Scalar(7));
        rig.rect.process_area(src, rect, r);
        ASSERT_EQ(cv::norm(rect(r), whole(r), cv::NORM_INF), 0) << size << " " << r;
      }
    }
  }
}

TEST(WindowFrontEnd, AWindowOnlyFrameRequiresTheFullFrontEndsPixels) {
  cv::RNG rng(21);
  const cv::Size size(320, 240);
  const Rig rig = make_rig(rng, size);
  for (const bool shading : {false, true}) {
    for (const bool rectify : {false, true}) {
      CameraFrontEnd fe(
          size, shading ? std::optional(shading::ShadingCorrection(rig.black, rig.white)) : std::nullopt,
          rectify ? std::optional(rig.rect) : std::nullopt);
      const cv::Mat raw = noise(rng, size);
      ImagePyramid full;
      fe.process(raw, full);
      EXPECT_FALSE(full.partial());
      ImagePyramid win;
      cv::Mat scratch;
      LevelAreas areas;
      areas.level[2] = cv::Rect(40, 30, 50, 60);
      areas.level[0] = cv::Rect(300, 200, 40, 60);  // partly outside: clipped
      fe.process_areas(raw, scratch, win, areas);
      EXPECT_TRUE(win.partial());  // levels 1 and 2 at least
      const auto same = [&](int lv, const cv::Rect& r) {
        const size_t i = static_cast<size_t>(lv);
        return cv::norm(win.level[i](r), full.level[i](r), cv::NORM_INF) == 0;
      };
      EXPECT_TRUE(same(2, areas.level[2]));
      EXPECT_TRUE(same(0, areas.level[0] & cv::Rect(cv::Point(0, 0), size)));
      for (int t = 0; t < 30; ++t) {
        const int lv = rng.uniform(0, kLevels);
        const cv::Rect r = random_rect(rng, fe.pyramid().size(lv));
        win.require(lv, r);
        EXPECT_TRUE((win.computed(lv) & r) == r);
        ASSERT_TRUE(same(lv, r)) << "shading " << shading << " rectify " << rectify << " level " << lv << r;
      }
      win.require_all();
      for (int lv = 0; lv < kLevels; ++lv)
        EXPECT_TRUE(same(lv, cv::Rect(cv::Point(0, 0), fe.pyramid().size(lv)))) << lv;
    }
  }
}

}  // namespace
}  // namespace headtrack::track
