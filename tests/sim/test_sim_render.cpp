// The simulator's truth against its own rendering: where truth.csv says a face is, it is.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>
#include <opencv2/videoio.hpp>

#include "io/frame_source.hpp"
#include "shading/shading_correction.hpp"
#include "sim/renderer.hpp"
#include "sim/rig.hpp"
#include "sim/sensor.hpp"
#include "sim_test_util.hpp"
#include "support/test_support.hpp"

namespace headtrack::sim {
namespace {

using testing::bright_centroid;
using testing::face_at;
using testing::write_blob_face;

cv::Vec3d random_point(cv::RNG& rng, const Rig& rig) {
  // Somewhere both cameras see the face whole.
  const double z = rng.uniform(1000.0, 2200.0);
  const double half = rig.half_view_mm(z);
  const double x = rng.uniform(rig.baseline_mm() - half + 120, half - 120);
  const double y = rng.uniform(-0.6, 0.6) * half * rig.size().height / rig.size().width;
  return {x, y, z};
}

TEST(SimRig, FocalLengthCalibrationAndDisparity) {
  const Rig rig(RigConfig{});
  EXPECT_NEAR(rig.focal_px(), 160.0 / std::tan(17.0 * std::numbers::pi / 180.0), 1e-9);
  EXPECT_DOUBLE_EQ(rig.cx(), 159.5);
  EXPECT_DOUBLE_EQ(rig.cy(), 119.5);
  const calib::StereoCalibration c = rig.calibration();
  EXPECT_EQ(c.image_size, cv::Size(320, 240));
  EXPECT_DOUBLE_EQ(c.T.at<double>(0), -300.0);
  EXPECT_EQ(cv::norm(c.R, cv::Mat::eye(3, 3, CV_64F)), 0.0);
  EXPECT_EQ(cv::norm(c.K1, c.K2), 0.0);
  EXPECT_EQ(cv::countNonZero(c.D1), 0);
  // The right camera is at x = baseline: x_r = x_l + T.
  const cv::Vec3d p(120, -40, 1540);
  const cv::Point2d l = rig.project(p, 0), r = rig.project(p, 1);
  EXPECT_DOUBLE_EQ(l.y, r.y);
  EXPECT_NEAR(l.x - r.x, 300.0 * rig.focal_px() / 1540.0, 1e-9);
  const cv::Mat K = c.K1;
  const cv::Mat X = (cv::Mat_<double>(3, 1) << p[0], p[1], p[2]);
  const cv::Mat xl = K * X, xr = K * (c.R * X + c.T);
  EXPECT_NEAR(xl.at<double>(0) / xl.at<double>(2), l.x, 1e-9);
  EXPECT_NEAR(xr.at<double>(0) / xr.at<double>(2), r.x, 1e-9);
  const Rig big(RigConfig{{640, 480}, 300, 34, 30});
  EXPECT_NEAR(big.focal_px(), 2 * rig.focal_px(), 1e-9);
}

TEST(SimRig, CalibrationRectifiesToTheSameRigAndTriangulatesTruth) {
  // calib.yml goes through the tracker's own rectification: it must come out as the identity, with the
  // same focal length, and its Q must turn the truth's pixels and disparity back into the truth's 3D.
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 480)}) {
    RigConfig rc;
    rc.size = size;
    const Rig rig(rc);
    const calib::Rectification r = calib::rectify(rig.calibration());
    EXPECT_NEAR(r.focal_px, rig.focal_px(), 1e-9);
    EXPECT_NEAR(r.baseline, 300, 1e-9);
    EXPECT_NEAR(r.P1.at<double>(0, 2), rig.cx(), 1e-9);
    EXPECT_NEAR(r.P1.at<double>(1, 2), rig.cy(), 1e-9);
    EXPECT_LT(cv::norm(r.R1, cv::Mat::eye(3, 3, CV_64F)), 1e-12);
    const cv::Vec3d p(80, -120, 1700);
    const cv::Point2d l = rig.project(p, 0);
    const cv::Mat h = r.Q * (cv::Mat_<double>(4, 1) << l.x, l.y, rig.disparity(p[2]), 1.0);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(h.at<double>(i) / h.at<double>(3), p[i], 1e-6);
  }
}

TEST(SimRender, DummyHeadIsWhereTruthSaysInBothImages) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = write_blob_face(tmp.path(), rect, test::seed());
  cv::RNG rng(test::seed());
  for (int trial = 0; trial < 12; ++trial) {
    Scene scene;
    scene.frames = 1;
    const Rig rig(scene.rig);
    scene.people.push_back(face_at(face, rect, random_point(rng, rig), "dummy"));
    Renderer r(scene);
    RenderedFrame f;
    r.render(0, f);
    ASSERT_EQ(f.truth.size(), 1u);
    const TruthRow& t = f.truth[0];
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " at " << t.position_mm);
    EXPECT_TRUE(t.visible);
    EXPECT_EQ(t.position_mm, *scene.people[0].trajectory.center);
    EXPECT_NEAR(t.disparity, rig.baseline_mm() * rig.focal_px() / t.position_mm[2], 1e-9);
    EXPECT_NEAR(t.left.x - t.right.x, t.disparity, 1e-9);
    EXPECT_DOUBLE_EQ(t.left.y, t.right.y);
    EXPECT_NEAR(t.face_px.width, rig.focal_px() * 140.0 / t.position_mm[2], 1e-9);
    // The blob at the face centre, measured in the images: truth within a tenth of a pixel.
    const cv::Point2d cl = bright_centroid(f.left, 120), cr = bright_centroid(f.right, 120);
    EXPECT_NEAR(cl.x, t.left.x, 0.1);
    EXPECT_NEAR(cl.y, t.left.y, 0.1);
    EXPECT_NEAR(cr.x, t.right.x, 0.1);
    EXPECT_NEAR(cr.y, t.right.y, 0.1);
    EXPECT_NEAR(cl.x - cr.x, t.disparity, 0.1);
    // The label map at the truth centre is this person.
    EXPECT_EQ(f.label_left.at<uchar>(cvRound(t.left.y), cvRound(t.left.x)), 1);
    EXPECT_EQ(f.label_right.at<uchar>(cvRound(t.right.y), cvRound(t.right.x)), 1);
  }
}

TEST(SimRender, OrlFaceTemplateMatchesTruthWithinOnePixel) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  cv::RNG rng(test::seed());
  for (int trial = 0; trial < 6; ++trial) {
    Scene scene;
    scene.frames = 1;
    scene.background.gray = 90;
    const Rig rig(scene.rig);
    PersonConfig p = orl_person(1 + trial * 6, 1, *data);
    p.trajectory.center = random_point(rng, rig);
    scene.people.push_back(p);
    Renderer r(scene);
    RenderedFrame f;
    r.render(0, f);
    const TruthRow& t = f.truth[0];
    SCOPED_TRACE(::testing::Message() << "trial " << trial << " at " << t.position_mm);
    // The face rectangle of the source, scaled to the size truth gives, matched in each image.
    const cv::Mat crop = static_cast<FaceCrop&>(r.appearance(1)).face();
    cv::Mat tmpl;
    cv::resize(crop, tmpl, cv::Size(cvRound(t.face_px.width), cvRound(t.face_px.height)), 0, 0,
               cv::INTER_AREA);
    for (int cam = 0; cam < 2; ++cam) {
      const cv::Mat& img = cam == 0 ? f.left : f.right;
      cv::Mat score;
      cv::matchTemplate(img, tmpl, score, cv::TM_CCOEFF_NORMED);
      cv::Point best;
      double top = 0;
      cv::minMaxLoc(score, nullptr, &top, nullptr, &best);
      EXPECT_GT(top, 0.75);
      const cv::Point2d c(best.x + (tmpl.cols - 1) / 2.0, best.y + (tmpl.rows - 1) / 2.0);
      const cv::Point2d want = cam == 0 ? t.left : t.right;
      EXPECT_NEAR(c.x, want.x, 1.0) << "camera " << cam;
      EXPECT_NEAR(c.y, want.y, 1.0) << "camera " << cam;
    }
  }
}

TEST(SimRender, NearerPersonOccludesFartherOne) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = write_blob_face(tmp.path(), rect, test::seed());
  for (int swap = 0; swap < 2; ++swap) {
    Scene scene;
    scene.frames = 1;
    // On the left camera's axis, so the two face centres coincide in the left image.
    const cv::Vec3d near(0, 0, 1300), far(0, 0, 2000);
    scene.people.push_back(face_at(face, rect, swap ? far : near, "a"));
    scene.people.push_back(face_at(face, rect, swap ? near : far, "b"));
    scene.people[1].gain = 0.5;  // tell them apart by brightness
    Renderer r(scene);
    RenderedFrame f;
    r.render(0, f);
    const int front = swap ? 2 : 1, back = swap ? 1 : 2;
    const TruthRow& tf = f.truth[static_cast<size_t>(front - 1)];
    const TruthRow& tb = f.truth[static_cast<size_t>(back - 1)];
    EXPECT_EQ(f.label_left.at<uchar>(cvRound(tf.left.y), cvRound(tf.left.x)), front);
    EXPECT_TRUE(tf.visible);
    // The farther face's centre is behind the nearer one: not visible, though in view.
    EXPECT_FALSE(tb.visible_left);
    EXPECT_FALSE(tb.visible);
    EXPECT_LT(tb.fraction_left, 0.05);
    EXPECT_GT(tf.fraction_left, 0.95);
    // The pixel shows the front person's brightness: its blob peak (220, or 110 at gain 0.5).
    const int peak = f.left.at<uchar>(cvRound(tf.left.y), cvRound(tf.left.x));
    EXPECT_NEAR(peak, front == 1 ? 220 : 110, 8);
  }
}

TEST(SimRender, LeavingTheViewClearsVisibleAndLabels) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = write_blob_face(tmp.path(), rect, test::seed());
  Scene scene;
  scene.frames = 240;
  PersonConfig p = face_at(face, rect, {150, 0, 1540}, "walker");
  p.trajectory.kind = TrajectoryConfig::Kind::Exit;
  p.trajectory.axis = 'x';
  p.trajectory.period_s = 8;  // 240 frames at 30 fps: one full period
  scene.people.push_back(p);
  Renderer r(scene);
  RenderedFrame f;
  int seen = 0, gone = 0;
  bool came_back = false, left_once = false;
  for (int i = 0; i < scene.frames; i += 3) {
    r.render(i, f);
    const TruthRow& t = f.truth[0];
    const bool in_l = r.rig().inside(t.left), in_r = r.rig().inside(t.right);
    EXPECT_EQ(t.visible_left, in_l) << "frame " << i;
    EXPECT_EQ(t.visible_right, in_r) << "frame " << i;
    EXPECT_EQ(t.visible, in_l && in_r);
    if (t.visible) {
      ++seen;
      if (left_once) came_back = true;
    } else {
      left_once = true;
      ++gone;
    }
    // Only this person is ever labelled.
    EXPECT_EQ(cv::countNonZero(f.label_left > 1) + cv::countNonZero(f.label_right > 1), 0);
  }
  r.render(60, f);  // a quarter period: the far turning point, out of both views
  EXPECT_FALSE(f.truth[0].visible);
  EXPECT_EQ(f.truth[0].fraction_left, 0);
  EXPECT_EQ(cv::countNonZero(f.label_left) + cv::countNonZero(f.label_right), 0);
  EXPECT_GT(seen, 10);
  EXPECT_GT(gone, 10);
  EXPECT_TRUE(came_back);
}

Scene noisy_scene(const std::filesystem::path& face, const cv::Rect& rect, uint64_t seed) {
  Scene scene;
  scene.frames = 3;
  scene.seed = seed;
  scene.sensor.noise_sigma = 3;
  scene.sensor.gain_sigma = 0.02;
  scene.sensor.offset = 4;
  scene.sensor.offset_sigma = 1;
  scene.sensor.vignetting = 0.3;
  scene.sensor.exposure = {1.0, 1.2};
  PersonConfig p = face_at(face, rect, {150, 0, 1540}, "target");
  p.trajectory.kind = TrajectoryConfig::Kind::Training;
  p.trajectory.center.reset();
  scene.people.push_back(p);
  return scene;
}

TEST(SimRender, DeterministicForASeed) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = write_blob_face(tmp.path(), rect, 5);
  const uint64_t seed = test::seed();
  Renderer a(noisy_scene(face, rect, seed)), b(noisy_scene(face, rect, seed)),
      c(noisy_scene(face, rect, seed + 1));
  RenderedFrame fa, fb, fc;
  // b renders frames out of order: every frame depends only on the seed and its number.
  b.render(2, fb);
  for (int i = 0; i < 3; ++i) {
    a.render(i, fa);
    b.render(i, fb);
    c.render(i, fc);
    EXPECT_EQ(cv::norm(fa.left, fb.left, cv::NORM_INF), 0) << "frame " << i;
    EXPECT_EQ(cv::norm(fa.right, fb.right, cv::NORM_INF), 0) << "frame " << i;
    EXPECT_EQ(cv::norm(fa.label_left, fb.label_left, cv::NORM_INF), 0);
    EXPECT_GT(cv::norm(fa.left, fc.left, cv::NORM_L1), 0) << "another seed gives other noise";
    EXPECT_EQ(fa.truth[0].position_mm, fc.truth[0].position_mm) << "the truth does not depend on the noise";
  }
  // Noise differs from frame to frame.
  RenderedFrame f0, f1;
  Scene still = noisy_scene(face, rect, seed);
  still.people[0].trajectory.kind = TrajectoryConfig::Kind::Static;
  Renderer s(still);
  s.render(0, f0);
  s.render(1, f1);
  EXPECT_GT(cv::norm(f0.left, f1.left, cv::NORM_L1), 0);
}

TEST(SimRender, MotionBlurSmearsAlongTheMotionAndKeepsTruth) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = write_blob_face(tmp.path(), rect, 3, 60);  // flat at the background's level
  Scene scene;
  scene.frames = 60;
  PersonConfig p = face_at(face, rect, {150, 0, 1540}, "mover");
  p.trajectory.kind = TrajectoryConfig::Kind::Sweep;
  p.trajectory.from = {-200, 0, 1540};
  p.trajectory.to = {500, 0, 1540};
  p.trajectory.period_s = 1;
  scene.people.push_back(p);
  Scene blurred = scene;
  blurred.sensor.shutter_ms = 30;
  Renderer sharp(scene), blur(blurred);
  RenderedFrame fs, fb;
  const int frame = 8;  // near mid-sweep, the fastest point
  sharp.render(frame, fs);
  blur.render(frame, fb);
  EXPECT_EQ(fs.truth[0].position_mm, fb.truth[0].position_mm);
  EXPECT_EQ(cv::norm(fs.label_left, fb.label_left, cv::NORM_INF), 0);
  // How far the face moved in the left image while the shutter was open.
  const Rig& rig = blur.rig();
  const Trajectory traj(p.trajectory, rig, 60);
  const double t = frame / rig.fps();
  const double len = rig.project(traj.at(t + 0.015), 0).x - rig.project(traj.at(t - 0.015), 0).x;
  ASSERT_GT(len, 15);
  // A box blur of length L adds L^2 / 12 to the blob's variance along x and nothing along y.
  auto moments = [](const cv::Mat& img) {
    double s = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) {
        const double v = img.at<uchar>(y, x) - 60.0;  // zero off the blob
        s += v, sx += v * x, sy += v * y, sxx += v * x * x, syy += v * y * y;
      }
    }
    const double mx = sx / s, my = sy / s;
    return cv::Vec3d(mx, sxx / s - mx * mx, syy / s - my * my);
  };
  const cv::Vec3d ms = moments(fs.left), mb = moments(fb.left);
  EXPECT_NEAR(mb[1] - ms[1], len * len / 12, 0.3 * len * len / 12);
  EXPECT_NEAR(mb[2], ms[2], 0.1 * ms[2]);
  EXPECT_NEAR(mb[0], fb.truth[0].left.x, 1.0);
}

TEST(SimSensor, ShadingTargetsCalibrateTheSameSensor) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = write_blob_face(tmp.path(), rect, 9);
  Scene scene;
  scene.seed = test::seed();
  scene.sensor.vignetting = 0.3;
  scene.sensor.gain_sigma = 0.03;
  scene.sensor.offset = 6;
  scene.sensor.offset_sigma = 2;
  scene.sensor.noise_sigma = 2;
  scene.sensor.exposure = {1.0, 0.85};
  // The calibration frames: averages of 64 white and 64 black frames (thesis 4.2.3, 512 there).
  std::array<cv::Mat, 2> white, black;
  for (ShadingTarget target : {ShadingTarget::White, ShadingTarget::Black}) {
    Scene s = scene;
    s.shading_target = target;
    s.people.push_back(face_at(face, rect, {150, 0, 1540}, "ignored"));
    Renderer r(s);
    std::array<cv::Mat, 2> sum{cv::Mat::zeros(s.rig.size, CV_32F), cv::Mat::zeros(s.rig.size, CV_32F)};
    RenderedFrame f;
    for (int i = 0; i < 64; ++i) {
      r.render(i, f);
      EXPECT_TRUE(f.truth.empty());
      EXPECT_EQ(cv::countNonZero(f.label_left), 0);
      cv::accumulate(f.left, sum[0]);
      cv::accumulate(f.right, sum[1]);
    }
    for (size_t cam = 0; cam < 2; ++cam) {
      (target == ShadingTarget::White ? white : black)[cam] = sum[cam] / 64.0;
    }
  }
  const Rig rig(scene.rig);
  for (size_t cam = 0; cam < 2; ++cam) {
    cv::Scalar mean, sd;
    cv::meanStdDev(white[cam], mean, sd);
    EXPECT_GT(sd[0] / mean[0], 0.05) << "vignetting and gain make the white field uneven";
    const cv::Rect centre(150, 110, 20, 20), corner(0, 0, 12, 12);
    const double ratio = (cv::mean(white[cam](corner))[0] - 6) / (cv::mean(white[cam](centre))[0] - 6);
    EXPECT_NEAR(ratio, 0.7, 0.04) << "30% lost in the corners";
    EXPECT_NEAR(cv::mean(black[cam])[0], 6, 0.3);
    EXPECT_NEAR(cv::mean(white[cam](centre))[0], 6 + 200 * (cam == 0 ? 1.0 : 0.85), 3);
  }
  // Shading correction from these frames flattens the white field of the same sensor.
  for (size_t cam = 0; cam < 2; ++cam) {
    cv::Mat w8, b8;
    white[cam].convertTo(w8, CV_8U);
    black[cam].convertTo(b8, CV_8U);
    const shading::ShadingCorrection sc(b8, w8);
    Scene s = scene;
    s.shading_target = ShadingTarget::White;
    s.sensor.noise_sigma = 0;  // one frame, judged without temporal noise
    Renderer r(s);
    RenderedFrame f;
    r.render(100, f);
    cv::Mat corrected;
    sc.apply(cam == 0 ? f.left : f.right, corrected);
    cv::Scalar mean, sd;
    cv::meanStdDev(corrected, mean, sd);
    EXPECT_LT(sd[0] / mean[0], 0.01) << "camera " << cam;
    cv::meanStdDev(cam == 0 ? f.left : f.right, mean, sd);
    EXPECT_GT(sd[0] / mean[0], 0.05) << "camera " << cam << " before correction";
  }
}

TEST(SimSensor, ExposureDifferenceBetweenCameras) {
  Scene scene;
  scene.background.gray = 100;
  scene.sensor.exposure = {1.0, 1.25};
  Renderer r(scene);
  RenderedFrame f;
  r.render(0, f);
  EXPECT_NEAR(cv::mean(f.left)[0], 100, 0.5);
  EXPECT_NEAR(cv::mean(f.right)[0], 125, 0.5);
}

TEST(SimSensor, PerCameraSettings) {
  Scene scene;
  scene.background.gray = 100;
  scene.sensor.per_camera[1].vignetting = 0.4;
  scene.sensor.per_camera[0].noise_sigma = 4;
  Renderer r(scene);
  RenderedFrame f;
  r.render(0, f);
  cv::Scalar mean, sd;
  cv::meanStdDev(f.left, mean, sd);
  EXPECT_NEAR(sd[0], 4, 0.3) << "left: noise, no vignetting";
  EXPECT_NEAR(mean[0], 100, 0.5);
  EXPECT_EQ(f.right.at<uchar>(120, 160), 100) << "right: no noise";
  EXPECT_NEAR(f.right.at<uchar>(0, 0), 60, 1) << "right: 40% lost in the corner";
}

TEST(SimRender, MiddleburyBackgroundIsReprojectedWithItsDisparity) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  Scene scene;
  scene.background = middlebury_background("cones", *data);
  Renderer r(scene);
  const Background& bg = r.background();
  ASSERT_FALSE(bg.disparity_left.empty());
  // Where the disparity is known, the right view at x - d shows what the left view shows at x;
  // the same comparison without the shift is far worse.
  double err = 0, err0 = 0;
  int n = 0;
  for (int y = 10; y < 230; y += 2) {
    for (int x = 60; x < 310; x += 2) {
      const double d = bg.disparity_left.at<float>(y, x);
      if (d <= 0) continue;
      const int xr = cvRound(x - d);
      if (xr < 1 || xr > 318) continue;
      err += std::abs(bg.radiance[0].at<float>(y, x) - bg.radiance[1].at<float>(y, xr));
      err0 += std::abs(bg.radiance[0].at<float>(y, x) - bg.radiance[1].at<float>(y, x));
      ++n;
    }
  }
  ASSERT_GT(n, 1000);
  err /= n;
  err0 /= n;
  EXPECT_LT(err, 12.0);
  EXPECT_LT(err * 2.5, err0);
  // Depth there: behind the people (cones: over 3.5 m in this rig).
  double dmax = 0;
  cv::minMaxLoc(bg.disparity_left, nullptr, &dmax);
  EXPECT_GT(r.rig().baseline_mm() * r.rig().focal_px() / dmax, 3500);
}

TEST(SimRender, VideoPersonIsCutOutAndTracked) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  Scene scene;
  scene.frames = 48;
  scene.background.gray = 0;
  PersonConfig p = video_person(*data, 100);
  scene.people.push_back(p);
  Renderer r(scene);
  RenderedFrame f;
  for (int i : {0, 24, 47}) {
    r.render(i, f);
    const TruthRow& t = f.truth[0];
    EXPECT_TRUE(t.visible) << "frame " << i;
    EXPECT_NEAR(t.left.x - t.right.x, t.disparity, 1e-9);
    EXPECT_NEAR(t.position_mm[2], 1540, 1e-9);
    // The cut-out: the label map covers a head-and-shoulders region, and the background stays black.
    const int area = cv::countNonZero(f.label_left);
    EXPECT_GT(area, 1500);
    EXPECT_LT(area, 12000);
    cv::Mat outside = f.label_left == 0;
    cv::erode(outside, outside, cv::Mat(), cv::Point(-1, -1), 2);
    // (Below the chest the bust fades out on purpose: judge the rows above it.)
    const cv::Rect body = cv::boundingRect(f.label_left);
    outside.rowRange(std::max(0, body.br().y - 8), outside.rows).setTo(0);
    double mx = 0;
    cv::minMaxLoc(f.left, nullptr, &mx, nullptr, nullptr, outside);
    EXPECT_LT(mx, 3) << "no blue-screen pixels outside the person";
    // The reference point lies inside the silhouette, within the face box of the person.
    EXPECT_EQ(f.label_left.at<uchar>(cvRound(t.left.y), cvRound(t.left.x)), 1);
  }
}

TEST(SimRender, VideoReferenceAgreesWithAFaceDetector) {
  // The video person's x, y is a point of its head silhouette; on frontal frames a face detector's
  // centre lies close to it (the scatter truth.csv reports).
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  cv::CascadeClassifier haar;
  const std::string cascade = "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml";
  if (!std::filesystem::exists(cascade) || !haar.load(cascade))
    HEADTRACK_MISSING() << cascade << " not installed";
  PersonConfig p = video_person(*data, 0);
  VideoPerson person(p);
  cv::VideoCapture cap(p.video.string());
  cv::Mat frame, gray;
  std::vector<double> dx, dy;
  for (int i = 0; i < 800 && cap.read(frame); ++i) {
    if (i % 40 != 0) continue;
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    std::vector<cv::Rect> faces;
    haar.detectMultiScale(gray, faces, 1.05, 6, 0, {80, 80});
    if (faces.size() != 1) continue;
    const Sprite& s = person.sample((i + 0.5) / cap.get(cv::CAP_PROP_FPS));
    dx.push_back(faces[0].x + (faces[0].width - 1) / 2.0 - s.ref.x);
    dy.push_back(faces[0].y + (faces[0].height - 1) / 2.0 - s.ref.y);
  }
  ASSERT_GE(dx.size(), 10u);
  auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  EXPECT_LT(std::abs(mean(dx)), 6.0);
  EXPECT_LT(std::abs(mean(dy)), 6.0);
  for (size_t i = 0; i < dx.size(); ++i) {
    EXPECT_LT(std::hypot(dx[i], dy[i]), 30.0) << "detection " << i;
  }
}

TEST(SimTrajectory, RulerStepsEveryTenCentimetres) {
  const Rig rig(RigConfig{});
  TrajectoryConfig c;
  c.kind = TrajectoryConfig::Kind::Ruler;
  c.axis = 'a';
  c.frames_per_step = 10;
  const Trajectory t(c, rig, 512);
  const cv::Vec3d s = sweet_spot(RigConfig{});
  // x: 9 steps -400..400, then y: 9, then z: 5 (-200..200).
  for (int k = 0; k < 23; ++k) {
    const cv::Vec3d p = t.at((k * 10 + 5) / rig.fps());
    cv::Vec3d want = s;
    if (k < 9) {
      want[0] += (k - 4) * 100.0;
    } else if (k < 18) {
      want[1] += (k - 13) * 100.0;
    } else {
      want[2] += (k - 20) * 100.0;
    }
    EXPECT_NEAR(cv::norm(p - want), 0, 1e-9) << "step " << k;
    EXPECT_EQ(t.at(k * 10 / rig.fps()), p) << "a step holds from its first frame";
  }
  EXPECT_EQ(t.at(1000), t.at(22 * 10 / rig.fps())) << "the last step holds";
}

TEST(SimTrajectory, TrainingStaysNearAndBehindTheSweetSpot) {
  const Rig rig(RigConfig{});
  TrajectoryConfig c;
  c.kind = TrajectoryConfig::Kind::Training;
  const Trajectory t(c, rig, 512);
  const cv::Vec3d s = sweet_spot(RigConfig{});
  double zsum = 0, max_step = 0;
  cv::Vec3d prev = t.at(0);
  for (int i = 0; i < 512; ++i) {
    const cv::Vec3d p = t.at(i / rig.fps());
    EXPECT_LT(std::abs(p[0] - s[0]), 60);
    EXPECT_LT(std::abs(p[1] - s[1]), 40);
    EXPECT_LT(std::abs(p[2] - s[2] - 80), 70);
    zsum += p[2];
    max_step = std::max(max_step, cv::norm(p - prev));
    prev = p;
  }
  EXPECT_GT(zsum / 512, s[2]) << "slightly behind the sweet spot on average";
  EXPECT_LT(max_step, 8) << "slow: under 8 mm per frame";
}

}  // namespace
}  // namespace headtrack::sim
