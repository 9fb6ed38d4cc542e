// `headtrack simulate` end to end: exit codes, messages, what is (and is not) written.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "sim_test_util.hpp"
#include "support/test_support.hpp"

namespace headtrack::sim {
namespace {

namespace fs = std::filesystem;

std::string bin() {
  return test::headtrack_binary().string();
}

std::vector<std::vector<std::string>> truth_rows(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  bool header = false;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      header = true;
      continue;
    }
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cols.push_back(c);
    rows.push_back(cols);
  }
  return rows;
}

TEST(SimulateCli, DummyRulerRecordingWithoutData) {
  test::TempDir tmp;
  cv::Rect rect;
  const auto face = testing::write_blob_face(tmp.path(), rect, 2);
  const fs::path out = tmp.path() / "ruler";
  const auto r =
      test::run_command(bin() + " simulate --out " + out.string() + " --target image:" + face.string() +
                        "@20,28,60,64 --trajectory ruler-x --frames 27 --noise 1 --seed 3");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = truth_rows(out / "truth.csv");
  ASSERT_EQ(rows.size(), 27u);
  // 9 steps of 3 frames: x = 150 - 400 ... 150 + 400 every 100 mm; out of view where the rig cannot see.
  for (size_t i = 0; i < rows.size(); ++i) {
    const size_t step = i / 3;
    EXPECT_NEAR(std::stod(rows[i][5]), 150.0 - 400.0 + 100.0 * static_cast<double>(step), 1e-6)
        << "row " << i;
    EXPECT_NEAR(std::stod(rows[i][7]), 1540.0, 1e-6);
  }
  EXPECT_EQ(rows[12][4], "1") << "the sweet spot is in view";
  EXPECT_EQ(rows[0][4], "0") << "x = -250 mm at 1540 mm is outside the right camera's view";
  // Same command, same seed: the same frames, byte for byte.
  const fs::path again = tmp.path() / "again";
  ASSERT_EQ(
      test::run_command(bin() + " simulate --out " + again.string() + " --target image:" + face.string() +
                        "@20,28,60,64 --trajectory ruler-x --frames 27 --noise 1 --seed 3")
          .status,
      0);
  for (const char* f : {"left/000013.png", "right/000026.png", "labels/left/000005.png", "truth.csv"}) {
    std::ifstream a(out / f, std::ios::binary), b(again / f, std::ios::binary);
    const std::string sa((std::istreambuf_iterator<char>(a)), {}),
        sb((std::istreambuf_iterator<char>(b)), {});
    EXPECT_EQ(sa, sb) << f;
  }
}

TEST(SimulateCli, BadInputNamesTheProblemAndWritesNothing) {
  test::TempDir tmp;
  const fs::path out = tmp.path() / "rec";
  auto r = test::run_command(bin() + " simulate --out " + out.string() +
                             " --target image:" + tmp.path().string() + "/missing_face.png");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing_face.png"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));

  std::ofstream(tmp.path() / "bad.yml") << "people:\n  - type: face\n    image: [1, 2\n";
  r = test::run_command(bin() + " simulate --out " + out.string() + " --scene " +
                        (tmp.path() / "bad.yml").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad.yml"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));

  r = test::run_command(bin() + " simulate --out " + out.string() +
                        " --trajectory zigzag --target image:x.png");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("zigzag"), std::string::npos) << r.output;
  r = test::run_command(bin() + " simulate --out " + out.string() + " --size 320by240 --target none");
  EXPECT_EQ(r.status, 2);  // a usage error
  EXPECT_NE(r.output.find("--size"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::is_empty(tmp.path() / "") || fs::exists(tmp.path() / "bad.yml"));
}

TEST(SimulateCli, ShadingTargetRecording) {
  test::TempDir tmp;
  const fs::path out = tmp.path() / "white";
  const auto r = test::run_command(bin() + " simulate --out " + out.string() +
                                   " --shading-target white --vignetting 0.3 --noise 2 --frames 4 --seed 5");
  ASSERT_EQ(r.status, 0) << r.output;
  const cv::Mat f = cv::imread((out / "left/000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(f.type(), CV_8UC1);
  EXPECT_NEAR(cv::mean(f(cv::Rect(150, 110, 20, 20)))[0], 200, 2);
  EXPECT_NEAR(cv::mean(f(cv::Rect(0, 0, 10, 10)))[0], 140, 5);
  EXPECT_TRUE(truth_rows(out / "truth.csv").empty());
}

TEST(SimulateCli, TrainingAndTestRecordingsFromSharedData) {
  const auto data = test::data_dir();
  if (!data) HEADTRACK_MISSING() << test::data_dir_hint();
  test::TempDir tmp;
  const fs::path out = tmp.path() / "test";
  const auto r =
      test::run_command(bin() + " simulate --data " + data->string() + " --out " + out.string() +
                        " --target video:600 --trajectory sweep-x --others 3 --background middlebury:cones "
                        "--frames 30 --size 640x480 --noise 1");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = truth_rows(out / "truth.csv");
  ASSERT_EQ(rows.size(), 30u * 4u);
  for (const auto& row : rows) {
    const int person = std::stoi(row[2]);
    EXPECT_TRUE(person >= 1 && person <= 4);
    // disparity = baseline * f / z and left_y == right_y for every row.
    const double f = 320.0 / std::tan(17.0 * 3.14159265358979323846 / 180.0);
    EXPECT_NEAR(std::stod(row[14]), 300.0 * f / std::stod(row[7]), 1e-3);
    EXPECT_EQ(row[9], row[11]);
  }
  EXPECT_EQ(rows[0][3], "target");
  EXPECT_TRUE(fs::exists(out / "background_disparity.png"));
  const cv::Mat img = cv::imread((out / "left/000029.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(img.size(), cv::Size(640, 480));
}

}  // namespace
}  // namespace headtrack::sim
