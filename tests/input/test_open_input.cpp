// The backend registry and stages/input: a camera backend is one registration in its own file; inputs
// spelled with its name reach it, file inputs reach io, and an unknown prefix lists what this build
// takes. The backend here is the test's own (no camera needed, and no backend named by the code under
// test), serving a few constant pairs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "capture/backend.hpp"
#include "input/open_input.hpp"
#include "support/test_support.hpp"

namespace headtrack::input {
namespace {

using ::testing::HasSubstr;

class TestCameras final : public capture::LiveSource {
 public:
  explicit TestCameras(capture::CameraSpec spec) : spec_(std::move(spec)) {}
  cv::Size size() const override { return {64, 48}; }
  double fps() const override { return 100; }
  std::string describe() const override { return "testcam:" + spec_.left + "," + spec_.right; }
  bool read(cv::Mat& l, cv::Mat& r, io::FrameInfo& info) override {
    return poll(l, r, info, 0) == PollResult::kPair;
  }
  PollResult poll(cv::Mat& l, cv::Mat& r, io::FrameInfo& info, int) override {
    if (stop_) return PollResult::kTimeout;
    l = cv::Mat(size(), CV_8UC1, cv::Scalar(10));
    r = cv::Mat(size(), CV_8UC1, cv::Scalar(20));
    info.frame_id = next_++;
    return PollResult::kPair;
  }
  void request_stop() override { stop_ = true; }
  const capture::CapturedPairInfo& last_pair() const override { return pair_; }
  capture::CaptureStats stats() const override { return {}; }
  double current_fps() const override { return 100; }
  bool supports_regions() const override { return spec_.layout == capture::CameraSpec::Layout::kPair; }
  void set_region_feedback(capture::RegionSource*) override {}

  capture::CameraSpec spec_;

 private:
  capture::CapturedPairInfo pair_;
  int64_t next_ = 0;
  bool stop_ = false;
};

int g_opened = 0;
double g_fps = 0;
const capture::BackendRegistration kTestBackend{
    {"testcam", "the test's own cameras", true,
     [](const capture::CameraSpec& spec,
        const capture::CaptureOptions& o) -> std::unique_ptr<capture::LiveSource> {
       ++g_opened;
       g_fps = o.fps;
       return std::make_unique<TestCameras>(spec);
     }}};

TEST(OpenInput, ACameraSpellingReachesItsBackendWithTheOptions) {
  const int before = g_opened;
  InputOptions o;
  o.cameras.fps = 321;
  Input in = open_input("testcam:a,b", o);
  EXPECT_EQ(g_opened, before + 1);
  EXPECT_EQ(g_fps, 321);
  ASSERT_NE(in.live, nullptr);
  EXPECT_EQ(static_cast<io::FrameSource*>(in.live), in.source.get());
  EXPECT_EQ(in.source->frame_count(), -1);
  EXPECT_TRUE(in.live->supports_regions());
  cv::Mat l, r;
  io::FrameInfo info;
  ASSERT_TRUE(in.source->read(l, r, info));
  EXPECT_EQ(l.at<uint8_t>(0, 0), 10);
  EXPECT_EQ(r.at<uint8_t>(0, 0), 20);
  in.live->request_stop();
  EXPECT_FALSE(in.source->read(l, r, info));

  Input sbs = open_input("testcam-sbs:one");
  ASSERT_NE(sbs.live, nullptr);
  EXPECT_FALSE(sbs.live->supports_regions());
  EXPECT_TRUE(is_camera_input("testcam:x,y"));
  EXPECT_FALSE(is_camera_input("nosuchcam:x,y"));
}

TEST(OpenInput, TheBackendListsAndHelpNameEveryRegisteredBackend) {
  bool found = false;
  for (const auto* b : capture::camera_backends()) found = found || b->name == "testcam";
  EXPECT_TRUE(found);
  EXPECT_THAT(input_spellings(), HasSubstr("testcam:LEFT,RIGHT"));
  EXPECT_THAT(input_spellings(), HasSubstr("testcam-sbs:CAM"));
  EXPECT_THAT(input_spellings(), HasSubstr("recording:DIR"));
}

TEST(OpenInput, AnUnknownPrefixNamesTheSpellingAndWhatThisBuildTakes) {
  try {
    open_input("nosuchcam:a,b");
    ADD_FAILURE() << "accepted";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("nosuchcam:a,b"));
    EXPECT_THAT(e.what(), HasSubstr("testcam:LEFT,RIGHT"));
    EXPECT_THAT(e.what(), HasSubstr("video:LEFT,RIGHT"));
  }
  // A malformed camera spelling is the registry's error, before the backend is asked.
  const int before = g_opened;
  EXPECT_THROW(open_input("testcam:only-one"), io::InputError);
  EXPECT_EQ(g_opened, before);
}

TEST(OpenInput, FileInputsReachIo) {
  headtrack::test::TempDir tmp;
  const Input in = [&] {
    try {
      return open_input((tmp.path() / "missing").string());
    } catch (const io::InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("does not exist"));
      return Input{};
    }
  }();
  EXPECT_EQ(in.live, nullptr);
}

}  // namespace
}  // namespace headtrack::input
