// Scene files, CSV trajectories and bad input.
#include <gtest/gtest.h>

#include <fstream>

#include "io/frame_source.hpp"
#include "sim/renderer.hpp"
#include "sim/scene.hpp"
#include "sim/simulation.hpp"
#include "sim/trajectory.hpp"
#include "sim_test_util.hpp"
#include "support/test_support.hpp"

namespace headtrack::sim {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

// Expects an InputError whose message contains every one of `parts`.
template <typename F>
void expect_input_error(F&& f, std::initializer_list<std::string> parts) {
  try {
    f();
    ADD_FAILURE() << "no error";
  } catch (const io::InputError& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(SimScene, ReadsAFullSceneFile) {
  test::TempDir tmp;
  cv::Rect rect;
  testing::write_blob_face(tmp.path(), rect, 1);
  write(tmp.path() / "path.csv", "frame,x_mm,y_mm,z_mm\n0,0,0,1500\n10,100,0,1500\n");
  write(tmp.path() / "scene.yml",
        "# a test scene\n"
        "frames: 20\nseed: 42\n"
        "rig: {width: 640, height: 480, baseline_mm: 250, hfov_deg: 40, fps: 60}\n"
        "background: {type: uniform, gray: 30}\n"
        "people:\n"
        "  - name: dummy\n"
        "    image: blob_face.png\n"
        "    rect: [20, 28, 60, 64]\n"
        "    face_width_mm: 150\n"
        "    trajectory: {type: ruler, axis: z, step_mm: 50, range_mm: 100}\n"
        "  - image: blob_face.png\n"
        "    trajectory: {type: csv, file: path.csv}\n"
        "  - image: blob_face.png\n"
        "    trajectory: {type: sweep, from: [0, 0, 1200], to: [300, 0, 1200], period_s: 4}\n"
        "sensor: {noise_sigma: 1.5, vignetting: 0.2, exposure_right: 1.1, shutter_ms: 5,\n"
        "         left: {noise_sigma: 0.5}, right: {vignetting: 0.3, exposure: 1.2}}\n");
  const Scene s = load_scene(tmp.path() / "scene.yml", {});
  EXPECT_EQ(s.frames, 20);
  EXPECT_EQ(s.seed, 42u);
  EXPECT_EQ(s.rig.size, cv::Size(640, 480));
  EXPECT_EQ(s.rig.baseline_mm, 250);
  EXPECT_EQ(s.rig.fps, 60);
  EXPECT_EQ(s.background.gray, 30);
  ASSERT_EQ(s.people.size(), 3u);
  EXPECT_EQ(s.people[0].name, "dummy");
  EXPECT_EQ(s.people[1].name, "person2");
  EXPECT_EQ(s.people[0].image, tmp.path() / "blob_face.png") << "relative to the scene file";
  EXPECT_EQ(*s.people[0].rect, rect);
  EXPECT_EQ(s.people[0].face_width_mm, 150);
  EXPECT_EQ(s.people[0].trajectory.kind, TrajectoryConfig::Kind::Ruler);
  EXPECT_EQ(s.people[0].trajectory.axis, 'z');
  EXPECT_EQ(s.people[1].trajectory.kind, TrajectoryConfig::Kind::Csv);
  EXPECT_EQ(s.people[2].trajectory.to, cv::Vec3d(300, 0, 1200));
  EXPECT_EQ(s.sensor.noise_sigma, 1.5);
  EXPECT_EQ(s.sensor.exposure[1], 1.2) << "the per-camera value wins";
  EXPECT_EQ(s.sensor.effective(0).noise_sigma, 0.5);
  EXPECT_EQ(s.sensor.effective(1).noise_sigma, 1.5);
  EXPECT_EQ(s.sensor.effective(0).vignetting, 0.2);
  EXPECT_EQ(s.sensor.effective(1).vignetting, 0.3);
  EXPECT_EQ(s.sensor.shutter_ms, 5);
  // It renders, and scene_to_yaml reads back to the same scene.
  Renderer r(s);
  RenderedFrame f;
  r.render(5, f);
  EXPECT_EQ(f.left.size(), cv::Size(640, 480));
  EXPECT_NEAR(f.truth[1].position_mm[0], 50, 1e-9) << "csv: halfway between frames 0 and 10";
  write(tmp.path() / "again.yml", scene_to_yaml(s));
  const Scene t = load_scene(tmp.path() / "again.yml", {});
  EXPECT_EQ(scene_to_yaml(t), scene_to_yaml(s));
}

TEST(SimScene, BadSceneFilesNameTheFileAndTheKey) {
  test::TempDir tmp;
  const fs::path f = tmp.path() / "bad.yml";
  write(f, "rig: {width: 320\npeople: [ {a: 1\n");
  expect_input_error([&] { load_scene(f, {}); },
                     {f.string(), "line 2: the '{' opened on line 1 is not closed"});
  write(f, "frames: 10\nrigg: {width: 320}\n");
  expect_input_error([&] { load_scene(f, {}); }, {f.string(), "rigg", "unknown key"});
  write(f, "people:\n  - image: x.png\n    trajectory: {type: zigzag}\n");
  expect_input_error([&] { load_scene(f, {}); }, {f.string(), "people[0].trajectory.type", "zigzag"});
  write(f, "frames: -3\n");
  expect_input_error([&] { load_scene(f, {}); }, {f.string(), "frames"});
  write(f, "people:\n  - type: face\n");
  expect_input_error([&] { load_scene(f, {}); }, {f.string(), "image"});
  write(f, "people:\n  - type: orl\n    subject: 3\n");
  expect_input_error([&] { load_scene(f, {}); }, {f.string(), "shared data"});
  write(f, "rig: {width: ten}\n");
  expect_input_error([&] { load_scene(f, {}); }, {f.string(), "width"});
  expect_input_error([&] { load_scene(tmp.path() / "missing.yml", {}); }, {"missing.yml", "no such file"});
}

TEST(SimScene, MissingFaceImageFailsBeforeAnythingIsWritten) {
  test::TempDir tmp;
  Scene s;
  s.frames = 2;
  PersonConfig p;
  p.image = tmp.path() / "no_such_face.png";
  s.people.push_back(p);
  SimulationOptions o;
  o.out = tmp.path() / "rec";
  expect_input_error([&] { write_simulation(s, o); }, {"no_such_face.png", "no such file"});
  EXPECT_TRUE(fs::is_empty(tmp.path())) << "nothing written, not even a temporary folder";
  // A rectangle outside the image, and a CSV trajectory that is not there.
  cv::Rect rect;
  s.people[0].image = testing::write_blob_face(tmp.path(), rect, 1);
  s.people[0].rect = cv::Rect(80, 80, 60, 60);
  expect_input_error([&] { write_simulation(s, o); }, {"blob_face.png", "not inside"});
  s.people[0].rect = rect;
  s.people[0].trajectory.kind = TrajectoryConfig::Kind::Csv;
  s.people[0].trajectory.csv = tmp.path() / "nope.csv";
  expect_input_error([&] { write_simulation(s, o); }, {"nope.csv"});
  write(tmp.path() / "bad.csv", "frame,x,y,z\n0,1,2,1500\n5,1,2\n");
  s.people[0].trajectory.csv = tmp.path() / "bad.csv";
  expect_input_error([&] { write_simulation(s, o); }, {"bad.csv line 3"});
  EXPECT_FALSE(fs::exists(o.out));
  // A person behind a plane background.
  s.people[0].trajectory = TrajectoryConfig{};
  s.people[0].trajectory.center = cv::Vec3d(150, 0, 2500);
  s.background.kind = BackgroundConfig::Kind::Plane;
  s.background.image = s.people[0].image;
  s.background.z_mm = 2000;
  expect_input_error([&] { write_simulation(s, o); }, {"person 1", "behind the background"});
  EXPECT_FALSE(fs::exists(o.out));
}

TEST(SimScene, WritesARecordingWithTruthLabelsAndCalibration) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = testing::write_blob_face(tmp.path(), rect, 1);
  Scene s;
  s.frames = 8;
  s.people.push_back(testing::face_at(face, rect, {150, 0, 1540}, "a"));
  s.people.push_back(testing::face_at(face, rect, {-100, 50, 2000}, "b"));
  SimulationOptions o;
  o.out = tmp.path() / "rec";
  write_simulation(s, o);
  for (const char* name :
       {"meta.yml", "timestamps.csv", "calib.yml", "truth.csv", "scene.yml", "left/000007.png",
        "right/000000.png", "labels/left/000007.png", "labels/right/000003.png"}) {
    EXPECT_TRUE(fs::exists(o.out / name)) << name;
  }
  const calib::StereoCalibration c = calib::load_calibration(o.out / "calib.yml");
  const calib::StereoCalibration want = Rig(s.rig).calibration();
  EXPECT_EQ(cv::norm(c.K1, want.K1), 0);
  EXPECT_EQ(cv::norm(c.T, want.T), 0);
  // truth.csv: the column row after the comments, then one row per frame and person.
  std::ifstream in(o.out / "truth.csv");
  std::string line;
  int rows = 0;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.rfind('#', 0) == 0) continue;
    if (!header) {
      EXPECT_EQ(
          line.rfind("frame,time_s,person,name,visible,x_mm,y_mm,z_mm,left_x,left_y,right_x,right_y", 0), 0u);
      header = true;
      continue;
    }
    ++rows;
  }
  EXPECT_EQ(rows, 16);
  // read_truth_csv gives back what the renderer said (to the file's precision).
  const std::vector<TruthRow> truth = read_truth_csv(o.out / "truth.csv");
  ASSERT_EQ(truth.size(), 16u);
  {
    Renderer again(s);
    RenderedFrame g;
    again.render(3, g);
    const TruthRow& a = truth[7];  // frame 3, person 2
    const TruthRow& b = g.truth[1];
    EXPECT_EQ(a.frame, 3);
    EXPECT_EQ(a.person, 2);
    EXPECT_EQ(a.name, "b");
    EXPECT_EQ(a.visible, b.visible);
    EXPECT_NEAR(cv::norm(a.position_mm - b.position_mm), 0, 1e-3);
    EXPECT_NEAR(a.left.x, b.left.x, 1e-4);
    EXPECT_NEAR(a.right.y, b.right.y, 1e-4);
    EXPECT_NEAR(a.disparity, b.disparity, 1e-4);
    EXPECT_NEAR(a.fraction_left, b.fraction_left, 1e-4);
  }
  write(tmp.path() / "broken.csv", "# x\nframe,time_s\n");
  expect_input_error([&] { read_truth_csv(tmp.path() / "broken.csv"); },
                     {"broken.csv' line 2", "column header"});
  // The label maps read back as they were rendered.
  Renderer r(s);
  RenderedFrame f;
  r.render(7, f);
  const cv::Mat l = cv::imread((o.out / "labels/left/000007.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(l.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(l, f.label_left, cv::NORM_INF), 0);
  const cv::Mat img = cv::imread((o.out / "right/000007.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(cv::norm(img, f.right, cv::NORM_INF), 0);
  // The project's own frame source reads it back, frame for frame.
  const auto source = io::open_source(o.out.string());
  EXPECT_EQ(source->frame_count(), 8);
  EXPECT_EQ(source->size(), cv::Size(320, 240));
  cv::Mat left, right;
  io::FrameInfo info;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(source->read(left, right, info));
    EXPECT_EQ(info.frame_id, i);
    r.render(i, f);
    EXPECT_EQ(cv::norm(left, f.left, cv::NORM_INF), 0) << "frame " << i;
    EXPECT_EQ(cv::norm(right, f.right, cv::NORM_INF), 0) << "frame " << i;
  }
  EXPECT_FALSE(source->read(left, right, info));
  // An existing recording is not replaced without overwrite.
  EXPECT_ANY_THROW(write_simulation(s, o));
  o.overwrite = true;
  write_simulation(s, o);
}

TEST(SimScene, OtherPeopleAreDistinctAndSeeded) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  const auto a = other_people(3, 7, RigConfig{}, *data), b = other_people(3, 7, RigConfig{}, *data);
  const auto c = other_people(3, 8, RigConfig{}, *data);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_NE(a[0].image, a[1].image);
  EXPECT_NE(a[1].image, a[2].image);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(a[i].image, b[i].image);
    EXPECT_EQ(a[i].trajectory.from, b[i].trajectory.from);
    EXPECT_TRUE(fs::exists(a[i].image)) << a[i].image;
  }
  EXPECT_FALSE(a[0].image == c[0].image && a[0].trajectory.from == c[0].trajectory.from);
}

}  // namespace
}  // namespace headtrack::sim

namespace headtrack::sim {
namespace {

TEST(SimScene, ExampleScenesLoadAndRender) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  const fs::path dir = fs::path(HEADTRACK_SOURCE_DIR) / "stages" / "sim" / "scenes";
  int n = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".yml") continue;
    SCOPED_TRACE(entry.path().string());
    const Scene s = load_scene(entry.path(), *data);
    Renderer r(s);
    RenderedFrame f;
    r.render(s.frames / 2, f);
    EXPECT_EQ(f.truth.size(), s.people.size());
    EXPECT_TRUE(f.truth.empty() || f.truth[0].visible);
    ++n;
  }
  EXPECT_GE(n, 3);
}

}  // namespace
}  // namespace headtrack::sim
