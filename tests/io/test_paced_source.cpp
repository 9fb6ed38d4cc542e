// PacedSource: each frame handed out at its recorded moment (timestamps, else the frame rate), scaled
// by the speed; late frames counted, never skipped. On a clock the test drives, so nothing depends on
// how fast this machine is.
#include <gtest/gtest.h>

#include <vector>

#include "io/paced_source.hpp"

namespace headtrack::io {
namespace {

// Frames with the timestamps given (ns), 4x2 pixels each holding the frame index.
class ListSource : public FrameSource {
 public:
  ListSource(std::vector<int64_t> ts, double fps) : ts_(std::move(ts)), fps_(fps) {}
  cv::Size size() const override { return {4, 2}; }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return static_cast<int64_t>(ts_.size()); }
  std::string describe() const override { return "list"; }
  bool read(cv::Mat& left, cv::Mat& right, FrameInfo& info) override {
    if (next_ >= ts_.size()) return false;
    left = cv::Mat(2, 4, CV_8U, cv::Scalar(static_cast<double>(next_)));
    right = left.clone();
    info.frame_id = static_cast<int64_t>(next_);
    info.left_timestamp_ns = info.right_timestamp_ns = ts_[next_];
    ++next_;
    return true;
  }

 private:
  std::vector<int64_t> ts_;
  double fps_;
  size_t next_ = 0;
};

// A clock that only moves when the source sleeps, or when the "consumer" spends time.
struct FakeClock {
  int64_t now = 1'000'000'000;
  std::vector<int64_t> sleeps;  // the moments slept until, as offsets from the first frame
  int64_t first = -1;
  PaceOptions options(double speed = 1.0) {
    PaceOptions o;
    o.speed = speed;
    o.now_ns = [this] { return now; };
    o.sleep_until_ns = [this](int64_t t) {
      sleeps.push_back(t - first);
      now = t;
    };
    return o;
  }
};

std::vector<int64_t> run(PacedSource& s, FakeClock& c, int64_t work_ns = 0) {
  cv::Mat l, r;
  FrameInfo info;
  std::vector<int64_t> returned;  // when each frame came back, from the first
  while (s.read(l, r, info)) {
    if (c.first < 0) c.first = c.now;
    returned.push_back(c.now - c.first);
    EXPECT_EQ(l.at<uint8_t>(0, 0), info.frame_id) << "the frame's own pixels";
    c.now += work_ns;
  }
  return returned;
}

TEST(PacedSource, EachFrameAtItsTimestamp) {
  // Uneven timestamps starting far from zero: only the differences count.
  FakeClock c;
  PacedSource s(std::make_unique<ListSource>(
                    std::vector<int64_t>{5'000'000'000, 5'010'000'000, 5'030'000'000, 5'031'000'000}, 100),
                c.options());
  EXPECT_EQ(run(s, c), (std::vector<int64_t>{0, 10'000'000, 30'000'000, 31'000'000}));
  EXPECT_EQ(s.stats().frames, 4);
  EXPECT_EQ(s.stats().late, 0);
  EXPECT_EQ(s.stats().slept_ns, 31'000'000);
}

TEST(PacedSource, SpeedScalesTheWaits) {
  FakeClock c;
  PacedSource s(std::make_unique<ListSource>(std::vector<int64_t>{0, 10'000'000, 20'000'000}, 100),
                c.options(2.0));
  EXPECT_EQ(run(s, c), (std::vector<int64_t>{0, 5'000'000, 10'000'000}));
}

TEST(PacedSource, WithoutIncreasingTimestampsTheFrameRatePaces) {
  FakeClock c;
  PacedSource s(std::make_unique<ListSource>(std::vector<int64_t>{0, 0, 0, 0}, 50), c.options());
  EXPECT_EQ(run(s, c), (std::vector<int64_t>{0, 20'000'000, 40'000'000, 60'000'000}));
}

TEST(PacedSource, ASlowReaderGetsEveryFrameLateAndCounted) {
  // 100 fps, but the reader spends 25 ms per frame: nothing is skipped, nothing slept, frames 1.. late.
  FakeClock c;
  PacedSource s(
      std::make_unique<ListSource>(std::vector<int64_t>{0, 10'000'000, 20'000'000, 30'000'000}, 100),
      c.options());
  EXPECT_EQ(run(s, c, 25'000'000), (std::vector<int64_t>{0, 25'000'000, 50'000'000, 75'000'000}));
  EXPECT_EQ(s.stats().frames, 4);
  EXPECT_EQ(s.stats().late, 3);
  EXPECT_EQ(s.stats().max_late_ns, 45'000'000);
  EXPECT_TRUE(c.sleeps.empty());
}

TEST(PacedSource, OnTheRealClockARunLastsAtLeastTheRecording) {
  // 6 frames 20 ms apart: at least 100 ms on the steady clock (a lower bound only: a loaded machine
  // may take longer, never shorter).
  PacedSource s(std::make_unique<ListSource>(
      std::vector<int64_t>{0, 20'000'000, 40'000'000, 60'000'000, 80'000'000, 100'000'000}, 50));
  cv::Mat l, r;
  FrameInfo info;
  const auto t0 = std::chrono::steady_clock::now();
  int n = 0;
  while (s.read(l, r, info)) ++n;
  EXPECT_EQ(n, 6);
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(100));
}

TEST(PacedSource, ASpeedMustBePositive) {
  for (const double speed : {0.0, -1.0}) {
    PaceOptions o;
    o.speed = speed;
    EXPECT_THROW(PacedSource(std::make_unique<ListSource>(std::vector<int64_t>{0}, 10), o),
                 std::invalid_argument)
        << speed;
  }
}

}  // namespace
}  // namespace headtrack::io
