// The peer detectors (stages/peers): each finds the hand-labelled faces of real photographs (dlib's
// PASCAL VOC examples in the shared data folder), finds nothing on images without a face, and refuses a
// missing, garbage or truncated model file with an error naming it.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>

#include "io/frame_source.hpp"
#include "peers/face_detector.hpp"
#include "support/test_support.hpp"

namespace headtrack::peers {
namespace {
namespace fs = std::filesystem;

struct LabelledImage {
  fs::path file;
  std::vector<cv::Rect> faces;
};

// dlib's imglab XML: <image file='F'> <box top='T' left='L' width='W' height='H'/> ... </image>.
std::vector<LabelledImage> read_imglab(const fs::path& xml) {
  std::ifstream in(xml);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<LabelledImage> out;
  const std::regex image_re("<image file='([^']+)'[^>]*>([\\s\\S]*?)</image>");
  const std::regex box_re("<box top='(-?\\d+)' left='(-?\\d+)' width='(\\d+)' height='(\\d+)'");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), image_re); it != std::sregex_iterator();
       ++it) {
    LabelledImage li;
    li.file = xml.parent_path() / (*it)[1].str();
    const std::string body = (*it)[2].str();
    for (auto b = std::sregex_iterator(body.begin(), body.end(), box_re); b != std::sregex_iterator(); ++b) {
      li.faces.emplace_back(std::stoi((*b)[2].str()), std::stoi((*b)[1].str()), std::stoi((*b)[3].str()),
                            std::stoi((*b)[4].str()));
    }
    out.push_back(std::move(li));
  }
  return out;
}

struct Score {
  int faces = 0, found = 0, false_positives = 0;
};

// A labelled face is found when a detection's centre lies in its box; a detection whose centre lies in
// no labelled box is a false positive.
Score score(FaceDetector& d, const std::vector<LabelledImage>& images) {
  Score s;
  for (const LabelledImage& li : images) {
    const cv::Mat img = cv::imread(li.file.string(), cv::IMREAD_GRAYSCALE);
    EXPECT_FALSE(img.empty()) << li.file;
    const std::vector<Detection> det = d.detect(img);
    std::vector<bool> used(li.faces.size(), false);
    for (const Detection& x : det) {
      const cv::Point2d c(x.box.x + x.box.width / 2, x.box.y + x.box.height / 2);
      bool in_any = false;
      for (size_t i = 0; i < li.faces.size(); ++i) {
        if (!cv::Rect2d(li.faces[i]).contains(c)) continue;
        in_any = true;
        used[i] = true;
      }
      s.false_positives += !in_any;
    }
    s.faces += static_cast<int>(li.faces.size());
    for (bool u : used) s.found += u;
  }
  return s;
}

std::optional<fs::path> pascal() {
  const auto data = test::data_dir();
  if (!data) return std::nullopt;
  const fs::path dir = *data / "faces" / "dlib_pascal";
  if (!fs::exists(dir / "testing.xml") || !fs::exists(dir / "training.xml")) return std::nullopt;
  return dir;
}

// The LBP cascade's smallest window is 45 px, and most labelled faces here are 37-44 px: it is run on
// the image enlarged twice, as the detector-only benchmark runs it beside the plain one.
std::unique_ptr<FaceDetector> make(PeerKind kind) {
  const auto data = test::data_dir();
  const fs::path model = default_model(kind, data.value_or(fs::path()));
  if (!fs::exists(model)) return nullptr;
  if (kind == PeerKind::kYuNet) return make_yunet(model);
  CascadeOptions o;
  if (kind == PeerKind::kLbp) o.upscale = 2;
  return make_cascade(kind, model, o);
}

std::string missing_model(PeerKind kind) {
  return "no model at " + default_model(kind, test::data_dir().value_or(fs::path())).string() + " (" +
         (kind == PeerKind::kYuNet ? test::data_dir_hint() : std::string("apt-get install opencv-data")) +
         ")";
}

class PeerOnPhotos : public ::testing::TestWithParam<PeerKind> {};

// Recall over the 10 PASCAL photographs (43 labelled faces, 37-109 px): the floors are below what each
// detector was seen to reach here (Haar 42 of 43, LBP on the doubled image 30, YuNet 43), far above
// chance.
TEST_P(PeerOnPhotos, FindsLabelledFaces) {
  const auto dir = pascal();
  if (!dir) GTEST_SKIP() << "faces/dlib_pascal not found: " << test::data_dir_hint();
  auto d = make(GetParam());
  if (!d) GTEST_SKIP() << missing_model(GetParam());
  std::vector<LabelledImage> images = read_imglab(*dir / "testing.xml");
  for (auto& li : read_imglab(*dir / "training.xml")) images.push_back(std::move(li));
  ASSERT_GE(images.size(), 8u);
  const Score s = score(*d, images);
  ASSERT_GT(s.faces, 30);
  const double recall = static_cast<double>(s.found) / s.faces;
  std::printf("%s: %d of %d faces (%.2f), %d false positives\n", d->name().c_str(), s.found, s.faces, recall,
              s.false_positives);
  const double floor = GetParam() == PeerKind::kYuNet ? 0.9 : GetParam() == PeerKind::kHaar ? 0.8 : 0.55;
  EXPECT_GE(recall, floor) << d->name() << ": " << s.found << " of " << s.faces << " faces, "
                           << s.false_positives << " false positives";
  EXPECT_LE(s.false_positives, s.faces) << d->name();
}

// Nothing to find: a flat field and a smooth gradient.
TEST_P(PeerOnPhotos, NothingOnImagesWithoutFaces) {
  auto d = make(GetParam());
  if (!d) GTEST_SKIP() << missing_model(GetParam());
  cv::Mat flat(240, 320, CV_8UC1, cv::Scalar(90));
  cv::Mat ramp(240, 320, CV_8UC1);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) ramp.at<uint8_t>(y, x) = static_cast<uint8_t>((x + y) * 255 / 560);
  EXPECT_TRUE(d->detect(flat).empty()) << d->name();
  EXPECT_TRUE(d->detect(ramp).empty()) << d->name();
  EXPECT_TRUE(d->detect(cv::Mat()).empty()) << d->name();
}

// A grey image and its BGR copy give the same boxes (the detectors convert one way or the other).
TEST_P(PeerOnPhotos, GreyAndColourAgree) {
  const auto dir = pascal();
  if (!dir) GTEST_SKIP() << "faces/dlib_pascal not found: " << test::data_dir_hint();
  auto d = make(GetParam());
  if (!d) GTEST_SKIP() << missing_model(GetParam());
  const cv::Mat grey = cv::imread((*dir / "2008_002506.jpg").string(), cv::IMREAD_GRAYSCALE);
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  const auto a = d->detect(grey), b = d->detect(bgr);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].box, b[i].box);
  EXPECT_FALSE(a.empty());
}

INSTANTIATE_TEST_SUITE_P(All, PeerOnPhotos,
                         ::testing::Values(PeerKind::kHaar, PeerKind::kLbp, PeerKind::kYuNet),
                         [](const auto& p) { return std::string(to_string(p.param)); });

// --- model files -----------------------------------------------------------------------------------------

std::string error_of(PeerKind kind, const fs::path& file) {
  try {
    if (kind == PeerKind::kYuNet) {
      make_yunet(file);
    } else {
      make_cascade(kind, file);
    }
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "";
}

class PeerModelFile : public ::testing::TestWithParam<PeerKind> {};

TEST_P(PeerModelFile, MissingGarbageAndTruncatedAreRefusedNamingTheFile) {
  test::TempDir dir;
  const fs::path missing = dir.path() / "no-such-model";
  std::string e = error_of(GetParam(), missing);
  EXPECT_NE(e.find(missing.string()), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  if (GetParam() != PeerKind::kYuNet) {
    EXPECT_NE(e.find("opencv-data"), std::string::npos) << e;
  }

  const fs::path garbage = dir.path() / "garbage.model";
  std::ofstream(garbage) << "this is not a model\n";
  e = error_of(GetParam(), garbage);
  EXPECT_NE(e.find(garbage.string()), std::string::npos) << e;

  const fs::path empty = dir.path() / "empty.model";
  std::ofstream(empty).flush();
  e = error_of(GetParam(), empty);
  EXPECT_NE(e.find(empty.string()), std::string::npos) << e;

  const fs::path real = default_model(GetParam(), test::data_dir().value_or(fs::path()));
  if (!fs::exists(real)) GTEST_SKIP() << "no model at " << real << " to truncate";
  const fs::path cut = dir.path() / ("truncated" + real.extension().string());
  {
    std::ifstream in(real, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  e = error_of(GetParam(), cut);
  EXPECT_NE(e.find(cut.string()), std::string::npos) << e;
}

INSTANTIATE_TEST_SUITE_P(All, PeerModelFile,
                         ::testing::Values(PeerKind::kHaar, PeerKind::kLbp, PeerKind::kYuNet),
                         [](const auto& p) { return std::string(to_string(p.param)); });

TEST(PeerKinds, ParseAndDefaults) {
  EXPECT_EQ(parse_peer_kind("haar"), PeerKind::kHaar);
  EXPECT_EQ(parse_peer_kind("lbp"), PeerKind::kLbp);
  EXPECT_EQ(parse_peer_kind("yunet"), PeerKind::kYuNet);
  EXPECT_THROW(parse_peer_kind("hog"), std::invalid_argument);
  EXPECT_EQ(default_model(PeerKind::kYuNet, "/d"), fs::path("/d/detectors/yunet/yunet_n_640_640.onnx"));
}

TEST(PeerNms, KeepsTheBestOfOverlappingBoxes) {
  std::vector<Detection> d = {{{0, 0, 10, 10}, 0.5}, {{1, 1, 10, 10}, 0.9}, {{30, 30, 10, 10}, 0.7}};
  const auto kept = non_maximum_suppression(d, 0.3);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_EQ(kept[0].score, 0.9);
  EXPECT_EQ(kept[1].score, 0.7);
  EXPECT_NEAR(intersection_over_union({0, 0, 10, 10}, {5, 0, 10, 10}), 50.0 / 150.0, 1e-12);
}

}  // namespace
}  // namespace headtrack::peers
