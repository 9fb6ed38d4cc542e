// Live capture end to end: `headtrack fake-cameras` processes serve a recording as GigE Vision cameras
// on 127.0.0.1 and 127.0.0.2 inside a network namespace this test creates (and deletes); the Aravis
// source captures them from inside it. Needs root for `ip netns add`; skips with a message otherwise.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>

#include "capture/aravis/aravis_source.hpp"
#include "engine/flow/region_feedback.hpp"
#include "live_test_util.hpp"

namespace headtrack::capture {
namespace {

using ::testing::HasSubstr;
using namespace headtrack::capture::test;
using Clock = std::chrono::steady_clock;

constexpr double kFps = 200;

class LiveCapture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    netns_ = new Netns();
    dir_ = new headtrack::test::TempDir();
    if (netns_->ok()) {
      write_test_recording(recording(), kFps);
      write_side_by_side_recording(dir_->path() / "sbs", kFps);
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete netns_;  // back to our namespace, and the test namespace deleted
    dir_ = nullptr;
    netns_ = nullptr;
  }
  void SetUp() override {
    if (!netns_->ok())
      HEADTRACK_MISSING() << "live capture tests need a network namespace: " << netns_->error();
  }

  static fs::path recording() { return dir_->path() / "rec"; }

  // Starts `headtrack fake-cameras` with extra arguments and waits until it serves.
  std::unique_ptr<Child> serve(std::vector<std::string> extra, const std::string& log_name,
                               const fs::path& rec = recording()) {
    std::vector<std::string> argv = {headtrack::test::headtrack_binary().string(),
                                     "fake-cameras",
                                     "--recording",
                                     rec.string(),
                                     "--fps",
                                     "200"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto child = std::make_unique<Child>(argv, dir_->path() / log_name);
    EXPECT_TRUE(child->started());
    EXPECT_TRUE(child->wait_for("serving until interrupted", std::chrono::seconds(10))) << child->output();
    return child;
  }

  // Reads (at most 10 s) until camera `index` is reported lost; false if it never was.
  static bool reads_until_lost(AravisSource& src, int index) {
    cv::Mat l, r;
    io::FrameInfo info;
    const auto end = Clock::now() + std::chrono::seconds(10);
    while (src.stats().cameras[static_cast<size_t>(index)].connected && Clock::now() < end)
      src.poll(l, r, info, 100);
    return !src.stats().cameras[static_cast<size_t>(index)].connected;
  }

  static CaptureOptions options() {
    CaptureOptions o;
    o.fps = kFps;
    return o;
  }

  // Reads `n` pairs (each within a bounded wait) and checks that both halves are the same frame of
  // the recording, whole, with the region the source reports. Returns the frame indices.
  static std::vector<int> read_checked(AravisSource& src, int n) {
    std::vector<int> indices;
    cv::Mat l, r;
    io::FrameInfo info;
    for (int k = 0; k < n; ++k) {
      if (src.poll(l, r, info, 3000) != AravisSource::PollResult::kPair) {
        ADD_FAILURE() << "no pair within 3 s after " << k << " pairs";
        break;
      }
      const int il = which_frame(0, l, src.last_pair().left_roi);
      const int ir = which_frame(1, r, src.last_pair().right_roi);
      EXPECT_GE(il, 0) << "pair " << info.frame_id << ": left is no frame of the recording";
      EXPECT_EQ(il, ir) << "pair " << info.frame_id << " mixes two frames; left: "
                        << describe_mismatch(0, l, src.last_pair().left_roi, std::max(il, ir))
                        << "; right: " << describe_mismatch(1, r, src.last_pair().right_roi, std::max(il, ir))
                        << "; camera frames " << src.last_pair().left_camera_frame << ", "
                        << src.last_pair().right_camera_frame;
      EXPECT_LE(std::llabs(info.left_timestamp_ns - info.right_timestamp_ns),
                static_cast<int64_t>(0.5e9 / kFps));
      indices.push_back(il);
    }
    return indices;
  }

  static Netns* netns_;
  static headtrack::test::TempDir* dir_;
};

Netns* LiveCapture::netns_ = nullptr;
headtrack::test::TempDir* LiveCapture::dir_ = nullptr;

TEST_F(LiveCapture, PairsTwoCamerasFrameByFrame) {
  auto cams = serve({}, "both.log");
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", options());
  EXPECT_EQ(src->size(), kSize);
  EXPECT_NEAR(src->fps(), kFps, 1);
  EXPECT_EQ(src->frame_count(), -1);

  cv::Mat l, r;
  io::FrameInfo info;
  int64_t last_id = -1;
  for (int k = 0; k < 60; ++k) {
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair);
    EXPECT_EQ(info.frame_id, last_id + 1);
    last_id = info.frame_id;
    const auto& pi = src->last_pair();
    EXPECT_EQ(pi.left_roi, cv::Rect({0, 0}, kSize));
    EXPECT_EQ(pi.right_roi, cv::Rect({0, 0}, kSize));
    const int il = which_frame(0, l, pi.left_roi), ir = which_frame(1, r, pi.right_roi);
    ASSERT_GE(il, 0);
    EXPECT_EQ(il, ir);
    // The cameras send frame floor(t / period) of the loop: the timestamp names the frame.
    const int64_t period_us = static_cast<int64_t>(1e6 / kFps);
    EXPECT_EQ(il, static_cast<int>((info.left_timestamp_ns / 1000 / period_us) % kFrames));
    EXPECT_GT(pi.left_arrival_ns, 0);
    EXPECT_GT(pi.right_arrival_ns, 0);
  }
  const auto s = src->stats();
  EXPECT_EQ(s.paired, 60);
  for (const auto& c : s.cameras) {
    EXPECT_TRUE(c.connected);
    EXPECT_EQ(c.incomplete, 0);
    EXPECT_EQ(c.disconnects, 0);
  }
  // Every frame taken from a camera was either returned in a pair, dropped with a reason, or waits.
  const int64_t received = s.cameras[0].received + s.cameras[1].received;
  EXPECT_GE(received, 2 * s.paired + s.dropped_total());
  EXPECT_LE(received, 2 * s.paired + s.dropped_total() + 2 * 8);
}

// Full frames are handed over without a copy: the Mats are views of the cameras' buffers, which stay
// out of the streams while a Mat refers to them (the camera never writes a frame that is still held) and
// go back when released: far more pairs than the streams have buffers are read with none held.
TEST_F(LiveCapture, FullFramesAreLentWithoutACopyAndGoBackWhenReleased) {
  auto cams = serve({}, "lent.log");
  CaptureOptions o = options();
  o.buffers = 8;
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  cv::Mat l, r;
  io::FrameInfo info;
  // Held: 3 pairs, each checked again after 20 more pairs went through the streams.
  std::vector<std::pair<cv::Mat, cv::Mat>> held;
  std::vector<int> held_frame;
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair);
    held.emplace_back(l, r);  // headers: the same pixels, one more reference
    held_frame.push_back(which_frame(0, l, src->last_pair().left_roi));
    ASSERT_GE(held_frame.back(), 0);
  }
  std::set<const uint8_t*> seen;
  for (const auto& [a, b] : held) {
    EXPECT_TRUE(seen.insert(a.data).second) << "two held frames share a buffer";
    EXPECT_TRUE(seen.insert(b.data).second) << "two held frames share a buffer";
  }
  const cv::Rect full({0, 0}, kSize);
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair) << "pair " << k;
    EXPECT_EQ(seen.count(l.data), 0u) << "a held frame's buffer was given out again";
    EXPECT_EQ(seen.count(r.data), 0u) << "a held frame's buffer was given out again";
  }
  for (size_t k = 0; k < held.size(); ++k) {
    EXPECT_EQ(which_frame(0, held[k].first, full), held_frame[k]) << "held frame " << k << " was overwritten";
    EXPECT_EQ(which_frame(1, held[k].second, full), held_frame[k])
        << "held frame " << k << " was overwritten";
  }
  held.clear();
  // 8 buffers a camera: 60 more pairs only if every released one went back.
  for (int k = 0; k < 60; ++k) ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair) << k;
  const auto s = src->stats();
  EXPECT_EQ(s.lent, 2 * s.paired);
  EXPECT_EQ(s.copied, 0);
  // Not by reconnecting: a camera whose buffers never came back would look lost and get a new stream.
  for (const auto& c : s.cameras) EXPECT_EQ(c.disconnects, 0);
  // The source can go before the last Mats: their buffers are freed then, not pushed to a closed stream.
  src.reset();
  l.release();
  r.release();
}

TEST_F(LiveCapture, OpensCamerasBySerialNumber) {
  auto cams = serve({}, "serial.log");
  auto src = open_aravis("aravis:HT-LEFT,HT-RIGHT", options());
  read_checked(*src, 10);
  const auto s = src->stats();
  EXPECT_EQ(s.cameras[0].address, "127.0.0.1");
  EXPECT_EQ(s.cameras[1].address, "127.0.0.2");
}

// `headtrack record --input aravis:...` (io::open_source hands camera specs to this source): the
// recording holds whole, matching pairs.
TEST_F(LiveCapture, RecordsLiveCamerasThroughTheCli) {
  auto cams = serve({}, "record.log");
  const fs::path out = dir_->path() / "recorded";
  const auto r = headtrack::test::run_command(
      headtrack::test::headtrack_binary().string() +
      " record --input aravis:127.0.0.1,127.0.0.2 --frames 20 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  io::RecordingSource rec(out);
  EXPECT_EQ(rec.frame_count(), 20);
  EXPECT_EQ(rec.size(), kSize);
  cv::Mat l, rr;
  io::FrameInfo info;
  const cv::Rect full({0, 0}, kSize);
  while (rec.read(l, rr, info)) {
    const int il = which_frame(0, l, full), ir = which_frame(1, rr, full);
    EXPECT_GE(il, 0) << "frame " << info.frame_id;
    // (Seen twice in about 40 runs on a machine at load 13: a right frame that is no frame of the
    // recording, every row wrong. Its first pixels help tell what it was.)
    EXPECT_EQ(il, ir) << "frame " << info.frame_id << " of " << r.output << "; right row 0 starts "
                      << cv::format(rr(cv::Rect(0, 0, 8, 2)), cv::Formatter::FMT_CSV)
                      << "; nonzero pixels: " << cv::countNonZero(rr);
  }
}

TEST_F(LiveCapture, SplitsASideBySideCamera) {
  auto cam = serve({"--only", "left"}, "sbs.log", dir_->path() / "sbs");
  auto src = open_aravis("aravis-sbs:127.0.0.1", options());
  EXPECT_EQ(src->size(), kSize);
  const auto idx = read_checked(*src, 20);
  EXPECT_EQ(idx.size(), 20u);
  const auto s = src->stats();
  EXPECT_EQ(s.paired, 20);
  EXPECT_TRUE(s.cameras[0].connected);
  EXPECT_THROW(src->set_roi(Side::kLeft, cv::Rect(0, 0, 10, 10)), io::InputError);
}

TEST_F(LiveCapture, SoftwareTriggerGivesMatchingPairs) {
  auto cams = serve({}, "trigger.log");
  CaptureOptions o = options();
  o.trigger = TriggerMode::kSoftware;
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  const auto idx = read_checked(*src, 20);
  EXPECT_EQ(idx.size(), 20u);
  EXPECT_EQ(src->stats().paired, 20);
}

TEST_F(LiveCapture, RegionOfInterestKeepsFullFrameCoordinates) {
  auto cams = serve({}, "roi.log");
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", options());
  read_checked(*src, 5);

  const cv::Rect roi(16, 8, 40, 30);
  src->set_roi(Side::kLeft, roi);
  EXPECT_EQ(src->roi(Side::kLeft), roi);
  cv::Mat l, r;
  io::FrameInfo info;
  // Frames read before the change may still arrive; then every left frame is the window.
  int windowed = 0;
  const auto end = Clock::now() + std::chrono::seconds(5);
  while (windowed < 10 && Clock::now() < end) {
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair);
    const auto& pi = src->last_pair();
    const int ir = which_frame(1, r, pi.right_roi);
    ASSERT_GE(ir, 0);
    EXPECT_EQ(pi.right_roi, cv::Rect({0, 0}, kSize));
    if (pi.left_roi == cv::Rect({0, 0}, kSize)) {
      EXPECT_EQ(windowed, 0) << "a full frame after the window took effect";
      continue;
    }
    EXPECT_EQ(pi.left_roi, roi);
    // The window's pixels are where they are in the full frame, and of the right frame.
    EXPECT_EQ(which_frame(0, l, pi.left_roi), ir);
    ++windowed;
  }
  EXPECT_EQ(windowed, 10);

  src->clear_roi(Side::kLeft);
  EXPECT_EQ(src->roi(Side::kLeft), cv::Rect({0, 0}, kSize));
  bool full_again = false;
  for (int k = 0; k < 50 && !full_again; ++k) {
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair);
    full_again = src->last_pair().left_roi == cv::Rect({0, 0}, kSize);
    if (full_again) {
      EXPECT_EQ(which_frame(0, l, src->last_pair().left_roi), which_frame(1, r, src->last_pair().right_roi));
    }
  }
  EXPECT_TRUE(full_again);

  EXPECT_THROW(src->set_roi(Side::kRight, cv::Rect(100, 80, 40, 30)), io::InputError);  // past the edge
  EXPECT_THROW(src->set_roi(Side::kRight, cv::Rect(0, 0, 0, 10)), io::InputError);
}

// Region feedback (engine/flow/region_feedback.hpp): what the planner asks for is applied to both cameras at
// the next read, with the same rows on both, and the full frame comes back when the face is lost.
TEST_F(LiveCapture, RegionFeedbackWindowsBothCamerasAndReturnsToTheFullFrame) {
  auto cams = serve({}, "feedback.log");
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", options());
  RoiPlannerOptions po;
  po.frame = kSize;
  po.margin_px = 4;
  po.lead_frames = 0;
  po.min_disparity = 4;
  po.max_disparity = 12;
  engine::flow::RegionFeedback feedback{RoiPlanner(po)};
  src->set_region_feedback(&feedback);
  read_checked(*src, 5);

  FaceObservation face;
  face.located = true;
  face.centre = {70, 40};
  face.window = {12, 10};
  const StereoRegions want = RoiPlanner(po).update(face);
  ASSERT_EQ(want.left.y, want.right.y);
  ASSERT_LT(want.left.area(), kSize.area());
  feedback.observe(face);

  // Pairs of frames read before the change may still come; then only windowed pairs.
  auto wait_for = [&](const StereoRegions& r) {
    cv::Mat l, rr;
    io::FrameInfo info;
    for (int k = 0; k < 40; ++k) {
      if (src->poll(l, rr, info, 3000) != AravisSource::PollResult::kPair) return false;
      const auto& pi = src->last_pair();
      EXPECT_EQ(which_frame(0, l, pi.left_roi), which_frame(1, rr, pi.right_roi)) << "pair " << info.frame_id;
      if (pi.left_roi == r.left && pi.right_roi == r.right) return true;
    }
    return false;
  };
  ASSERT_TRUE(wait_for(want)) << "the regions never took effect";
  EXPECT_EQ(src->roi(Side::kLeft), want.left);
  EXPECT_EQ(src->roi(Side::kRight), want.right);
  const auto windowed = read_checked(*src, 10);
  EXPECT_EQ(windowed.size(), 10u);
  EXPECT_EQ(src->last_pair().left_roi, want.left);

  feedback.observe(FaceObservation{});  // lost: the full frame again
  const cv::Rect full({0, 0}, kSize);
  ASSERT_TRUE(wait_for({full, full})) << "the full frame never came back";
  const auto s = src->stats();
  EXPECT_EQ(s.region_changes, 4);
  EXPECT_GE(s.windowed_pairs, 10);
  EXPECT_EQ(feedback.stats().changes, 2);
  EXPECT_EQ(feedback.stats().full_frame_returns, 1);
}

// Reads pairs until both halves carry regions of the sizes `want` has at want's places (at most
// `max_pairs`), checking every half against the recording frame its timestamp names (the fake cameras
// send frame timestamp / recording period), whatever region it carries. Returns the pairs' timestamps
// (the last one the first read fully through `want`), and counts in `mixed` the pairs whose halves were
// read through regions of two settings (one camera already moved, the other not yet), and in `between`
// the halves read through neither `want` nor `from` (a frame filled between a camera's OffsetX and
// OffsetY writes).
std::vector<int64_t> read_until_regions(AravisSource& src, const StereoRegions& want, int max_pairs,
                                        int* mixed = nullptr, const StereoRegions* from = nullptr,
                                        int* between = nullptr) {
  std::vector<int64_t> stamps;
  cv::Mat l, r;
  io::FrameInfo info;
  constexpr int64_t kRecordingPeriodNs = static_cast<int64_t>(1e9 / kFps);
  for (int k = 0; k < max_pairs; ++k) {
    if (src.poll(l, r, info, 3000) != AravisSource::PollResult::kPair) {
      ADD_FAILURE() << "no pair within 3 s";
      break;
    }
    const auto& pi = src.last_pair();
    const int at = static_cast<int>((info.left_timestamp_ns / kRecordingPeriodNs) % kFrames);
    EXPECT_EQ(info.left_timestamp_ns, info.right_timestamp_ns) << "pair " << info.frame_id;
    EXPECT_EQ(which_frame(0, l, pi.left_roi), at)
        << "pair " << info.frame_id << ", left through " << pi.left_roi << ": "
        << describe_mismatch(0, l, pi.left_roi, at);
    EXPECT_EQ(which_frame(1, r, pi.right_roi), at)
        << "pair " << info.frame_id << ", right through " << pi.right_roi << ": "
        << describe_mismatch(1, r, pi.right_roi, at);
    stamps.push_back(info.left_timestamp_ns);
    const bool left_new = pi.left_roi == want.left, right_new = pi.right_roi == want.right;
    if (from != nullptr && between != nullptr)
      *between += static_cast<int>(!left_new && pi.left_roi != from->left) +
                  static_cast<int>(!right_new && pi.right_roi != from->right);
    if (left_new && right_new) return stamps;
    if (mixed != nullptr && left_new != right_new) ++*mixed;
  }
  ADD_FAILURE() << "the regions " << want.left << " / " << want.right << " never took effect";
  return stamps;
}

int64_t realtime_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// A region that only moves (same width and height, new offsets) is written while the cameras stream:
// no restart, no startup drop, no frame lost, and the frames after the move carry the new offsets and the
// recording's pixels there at their moment. A new size still stops and restarts both cameras.
TEST_F(LiveCapture, ARegionMoveIsAppliedWhileStreamingWithoutLosingFrames) {
  auto cams = serve({}, "move.log");
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", options());
  read_checked(*src, 5);
  const StereoRegions a{cv::Rect(16, 8, 40, 30), cv::Rect(4, 8, 40, 30)};
  src->set_rois(a.left, a.right);  // from the full frame: a new size
  auto s = src->stats();
  EXPECT_EQ(s.restarts, 2);
  EXPECT_EQ(s.region_moves, 0);
  read_until_regions(*src, a, 60);
  read_checked(*src, 10);

  constexpr int64_t kPeriodNs = static_cast<int64_t>(1e9 / kFps);
  const StereoRegions b{cv::Rect(60, 40, 40, 30), cv::Rect(48, 40, 40, 30)};
  for (int round = 0; round < 2; ++round) {  // there and back
    const StereoRegions& to = round == 0 ? b : a;
    const auto before = src->stats();
    cv::Mat l, r;
    io::FrameInfo info;
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair);
    const int64_t stamp_before = info.left_timestamp_ns;
    const int64_t asked_at = realtime_ns();
    const auto t0 = Clock::now();
    src->set_rois(to.left, to.right);
    const double call_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    s = src->stats();
    EXPECT_EQ(s.region_moves, before.region_moves + 2) << "both cameras moved while streaming";
    EXPECT_EQ(s.region_changes, before.region_changes + 2);
    EXPECT_EQ(s.restarts, before.restarts) << "a move restarted a camera";
    EXPECT_EQ(src->roi(Side::kLeft), to.left);
    EXPECT_EQ(src->roi(Side::kRight), to.right);
    int mixed = 0;
    const auto stamps = read_until_regions(*src, to, 40, &mixed);
    ASSERT_FALSE(stamps.empty());
    // Every camera slot from the last pair before the move to the first one through the new regions was
    // read as a pair (at most one lost per camera: two slots), but for the slots that passed while this
    // thread was held in set_rois: the offset writes are control round trips to the cameras, 0.5 ms on a
    // quiet machine and 13-65 ms with the cameras' process starved (4 busy loops beside the test), and
    // what arrives meanwhile goes stale (a live source keeps the newest pair). A move must not restart a
    // camera (startup drops) or deliver a frame of the wrong size (bad format).
    const int64_t slots = (stamps.back() - stamp_before) / kPeriodNs;
    const int64_t lost = slots - static_cast<int64_t>(stamps.size());
    std::printf(
        "move %d: set_rois %.2f ms, %zu pairs to the first through the new regions (%d with one half "
        "moved), %lld slots lost, first new frame %.1f ms after the call\n",
        round, call_ms, stamps.size(), mixed, static_cast<long long>(lost),
        static_cast<double>(stamps.back() - asked_at) / 1e6);
    const auto now = src->stats();
    std::string drops;
    for (size_t k = 0; k < static_cast<size_t>(FrameDrop::kCount); ++k)
      if (now.dropped[k] != before.dropped[k])
        drops += fmt::format(" {} {}", frame_drop_name(static_cast<FrameDrop>(k)),
                             now.dropped[k] - before.dropped[k]);
    std::printf("  across it: received left %lld right %lld, dropped:%s\n",
                static_cast<long long>(now.cameras[0].received - before.cameras[0].received),
                static_cast<long long>(now.cameras[1].received - before.cameras[1].received),
                drops.empty() ? " none" : drops.c_str());
    const int64_t held_slots =
        static_cast<int64_t>(std::ceil(call_ms * 1e6 / static_cast<double>(kPeriodNs)));
    EXPECT_LE(lost, 2 + held_slots) << "frames lost across the move";
    EXPECT_EQ(now.dropped_for(FrameDrop::kStartup), before.dropped_for(FrameDrop::kStartup));
    EXPECT_EQ(now.dropped_for(FrameDrop::kBadFormat), before.dropped_for(FrameDrop::kBadFormat));
    // The frames the cameras filled after the move carry the new offsets: through the old regions came
    // only frames filled before it, which wait in the streams' buffers (options().buffers per camera),
    // the one being filled and one the pairer holds. Counted in frames, not in host time (a loaded
    // machine delays the reader, never the offsets a frame carries).
    EXPECT_LE(static_cast<int64_t>(stamps.size()) - 1, options().buffers + 2) << "the move took effect late";
    const auto after = read_checked(*src, 20);
    EXPECT_EQ(after.size(), 20u);
    EXPECT_EQ(src->last_pair().left_roi, to.left);
    EXPECT_EQ(src->last_pair().right_roi, to.right);
    s = src->stats();
    EXPECT_EQ(s.dropped_for(FrameDrop::kStartup), before.dropped_for(FrameDrop::kStartup))
        << "a startup drop: a camera was restarted";
  }

  // A new size: stop, set, start on both cameras.
  const auto before = src->stats();
  const StereoRegions c{cv::Rect(60, 40, 50, 30), cv::Rect(48, 40, 50, 30)};
  src->set_rois(c.left, c.right);
  s = src->stats();
  EXPECT_EQ(s.restarts, before.restarts + 2);
  EXPECT_EQ(s.region_moves, before.region_moves);
  read_until_regions(*src, c, 60);
  read_checked(*src, 5);
  EXPECT_EQ(src->stats().dropped_for(FrameDrop::kStartup), before.dropped_for(FrameDrop::kStartup) + 2)
      << "each restarted camera's first frame";
}

// At 1000 fps (a 1 ms period) the two cameras' offset writes often fall on either side of a frame: a pair
// may then hold one half read before the move and one after. Each half is checked against the recording
// through the region it carries, and every pair counts at the region rate (a move changes no rate), none
// as read across a change.
TEST_F(LiveCapture, PairsReadAcrossMovesAreRightAndCountAtTheRegionRate) {
  auto cams = serve({}, "move-fast.log");
  CaptureOptions o = options();
  o.roi_fps = 1000;
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  read_checked(*src, 5);
  const StereoRegions a{cv::Rect(16, 8, 40, 30), cv::Rect(4, 8, 40, 30)};
  const StereoRegions b{cv::Rect(60, 40, 40, 30), cv::Rect(48, 40, 40, 30)};
  src->set_rois(a.left, a.right);
  read_until_regions(*src, a, 100);
  const auto before = src->stats();
  ASSERT_EQ(before.rates.size(), 2u);
  int mixed = 0, between = 0;
  for (int m = 0; m < 30; ++m) {
    const StereoRegions& to = m % 2 == 0 ? b : a;
    const StereoRegions& from = m % 2 == 0 ? a : b;
    src->set_rois(to.left, to.right);
    read_until_regions(*src, to, 60, &mixed, &from, &between);
    read_checked(*src, 2);
  }
  const auto s = src->stats();
  std::printf(
      "30 moves at 1000 fps: %d pairs with one half moved and the other not, %d halves read between "
      "a camera's two offset writes\n",
      mixed, between);
  EXPECT_EQ(s.region_moves, before.region_moves + 60);
  EXPECT_EQ(s.restarts, before.restarts);
  EXPECT_EQ(s.rate_unknown, before.rate_unknown) << mixed << " pairs read across a move";
  EXPECT_EQ(s.rates[1].pairs - before.rates[1].pairs, s.paired - before.paired);
}

// A camera whose offsets are locked while it acquires (fake-cameras --lock-offsets, as on some real
// cameras) gets its moves with acquisition stopped and restarted, says so once and remembers it; its
// partner still moves while streaming, and every pair is right whatever regions its halves carry.
TEST_F(LiveCapture, ACameraWithOffsetsLockedWhileStreamingMovesWithARestart) {
  auto left = serve({"--only", "left", "--lock-offsets"}, "locked-left.log");
  auto right = serve({"--only", "right"}, "locked-right.log");
  CaptureOptions o = options();
  std::vector<std::string> logged;
  o.log = [&logged](const std::string& line) { logged.push_back(line); };
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  read_checked(*src, 5);
  const StereoRegions a{cv::Rect(16, 8, 40, 30), cv::Rect(4, 8, 40, 30)};
  src->set_rois(a.left, a.right);
  read_until_regions(*src, a, 60);
  EXPECT_TRUE(logged.empty());
  const auto before = src->stats();
  const StereoRegions b{cv::Rect(60, 40, 40, 30), cv::Rect(48, 40, 40, 30)};
  src->set_rois(b.left, b.right);
  auto s = src->stats();
  EXPECT_EQ(s.region_moves, before.region_moves + 1) << "the right camera moved while streaming";
  EXPECT_EQ(s.restarts, before.restarts + 1) << "the left camera restarted";
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_THAT(logged[0], HasSubstr("camera '127.0.0.1' takes no region move while it streams"));
  EXPECT_THAT(logged[0], HasSubstr("OffsetX is locked while it streams"));
  read_until_regions(*src, b, 80);
  read_checked(*src, 10);
  // Remembered: the next move restarts it without asking again.
  src->set_rois(a.left, a.right);
  s = src->stats();
  EXPECT_EQ(s.region_moves, before.region_moves + 2);
  EXPECT_EQ(s.restarts, before.restarts + 2);
  EXPECT_EQ(logged.size(), 1u);
  read_until_regions(*src, a, 80);
}

// A region rate (CaptureOptions::roi_fps): while a region is held both cameras run at it, as the pairs'
// camera timestamps show, and the recording still plays in world time (a timestamp names the frame
// timestamp / recording period); the full frame brings the full-frame rate back.
TEST_F(LiveCapture, RegionRateRaisesBothCamerasWhileARegionIsHeld) {
  auto cams = serve({}, "region-rate.log");
  CaptureOptions o = options();
  o.roi_fps = 1000;  // the fake camera's highest rate: a period of 1000 us
  std::vector<std::string> logged;
  o.log = [&logged](const std::string& line) { logged.push_back(line); };
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  EXPECT_EQ(src->current_fps(), kFps);
  read_checked(*src, 5);

  constexpr int64_t kRecordingPeriodNs = static_cast<int64_t>(1e9 / kFps);
  const cv::Rect full({0, 0}, kSize);
  // Pairs until `left_roi` takes effect, then `n` more: each checked against the frame its timestamp
  // names. Returns how many timestamps lie off the full-frame rate's 5 ms grid.
  const auto read_at = [&](const cv::Rect& left_roi, int n) {
    cv::Mat l, r;
    io::FrameInfo info;
    int off_grid = 0, got = 0;
    for (int k = 0; k < 200 && got < n; ++k) {
      if (src->poll(l, r, info, 3000) != AravisSource::PollResult::kPair) {
        ADD_FAILURE() << "no pair within 3 s";
        break;
      }
      const auto& pi = src->last_pair();
      if (pi.left_roi != left_roi) {
        EXPECT_EQ(got, 0) << "the old region came back";
        continue;
      }
      ++got;
      const int il = which_frame(0, l, pi.left_roi), ir = which_frame(1, r, pi.right_roi);
      EXPECT_GE(il, 0);
      EXPECT_EQ(il, ir) << "pair " << info.frame_id;
      EXPECT_EQ(info.left_timestamp_ns, info.right_timestamp_ns) << "one slot, one timestamp";
      EXPECT_EQ(info.left_timestamp_ns % 1'000'000, 0) << "the start of a 1 ms slot";
      EXPECT_EQ(il, static_cast<int>((info.left_timestamp_ns / kRecordingPeriodNs) % kFrames))
          << "the frame of the recording at that moment";
      off_grid += info.left_timestamp_ns % kRecordingPeriodNs != 0;
    }
    EXPECT_EQ(got, n) << "the region never took effect";
    return off_grid;
  };

  // A window on the left camera only: both cameras change rate (pairing needs one rate).
  const cv::Rect roi(16, 8, 40, 30);
  src->set_roi(Side::kLeft, roi);
  EXPECT_EQ(src->current_fps(), 1000);
  auto s = src->stats();
  ASSERT_EQ(s.rates.size(), 2u);
  EXPECT_EQ(s.rates[1].asked, 1000);
  EXPECT_NEAR(s.rates[1].taken[0], 1000, 1e-6);
  EXPECT_NEAR(s.rates[1].taken[1], 1000, 1e-6);
  EXPECT_EQ(s.rate_changes, 1);
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_THAT(logged[0], HasSubstr("1000 fps asked"));
  EXPECT_THAT(logged[0], HasSubstr("took 1000 / 1000 fps"));
  // At 200 fps every timestamp lies on the 5 ms grid; at 1000 fps four in five lie off it, whichever
  // pairs a slow reader keeps.
  const int off_grid = read_at(roi, 30);
  EXPECT_GE(off_grid, 10) << "the cameras did not run faster";

  src->clear_roi(Side::kLeft);
  EXPECT_EQ(src->current_fps(), kFps);
  EXPECT_EQ(read_at(full, 20), 0) << "a timestamp off the full-frame rate's grid after the return";
  s = src->stats();
  EXPECT_EQ(s.rate_changes, 2);
  EXPECT_EQ(s.rates[0].times_set, 2);
  ASSERT_EQ(logged.size(), 2u);
  EXPECT_THAT(logged[1], HasSubstr("200 fps asked (full frame)"));
  // Every pair counted at the rate it was read at, by the regions its halves carry.
  int64_t by_rate = s.rate_unknown;
  for (const auto& r : s.rates) by_rate += r.pairs;
  EXPECT_EQ(by_rate, s.paired);
  EXPECT_GE(s.rates[1].pairs, 30);
  EXPECT_GE(s.rates[0].pairs, 25);
}

// With a readout limit (fake-cameras --line-time-us: the shortest period is max(1000 us, Height x line
// time)), a region's rate is capped by the bound the camera reports after its region was set, and both
// cameras run at the lower of their two bounds.
TEST_F(LiveCapture, RegionRateIsTheLowerOfBothCamerasBoundsAtTheirRegions) {
  constexpr int kLineUs = 42;  // full frame: 96 x 42 = 4032 us, at most 248 fps
  auto left = serve({"--only", "left", "--line-time-us", std::to_string(kLineUs)}, "readout-left.log");
  auto right = serve({"--only", "right"}, "readout-right.log");
  CaptureOptions o = options();
  o.roi_fps = 1000;  // possible at the left camera's smallest region (1 row: 1000 us)
  std::vector<std::string> logged;
  o.log = [&logged](const std::string& line) { logged.push_back(line); };
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  read_checked(*src, 5);

  // 30 rows: the left camera's shortest period is 30 x 42 = 1260 us (793.65 fps), the right's 1000 us.
  const cv::Rect left_roi(16, 8, 40, 30), right_roi(0, 8, kSize.width, 30);
  src->set_rois(left_roi, right_roi);
  const double expected = 1e6 / (30 * kLineUs);
  EXPECT_NEAR(src->current_fps(), expected, 0.01);
  const auto s = src->stats();
  ASSERT_EQ(s.rates.size(), 2u);
  EXPECT_NEAR(s.rates[1].taken[0], expected, 0.01);
  EXPECT_NEAR(s.rates[1].taken[1], expected, 0.01) << "both cameras at the lower bound";
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_THAT(logged[0], HasSubstr("upper bounds at the new regions 793.651 / 1000 fps"));
  cv::Mat l, r;
  io::FrameInfo info;
  int windowed = 0;
  for (int k = 0; k < 200 && windowed < 20; ++k) {
    ASSERT_EQ(src->poll(l, r, info, 3000), AravisSource::PollResult::kPair);
    if (src->last_pair().left_roi != left_roi) continue;
    ++windowed;
    EXPECT_EQ(info.left_timestamp_ns % (30 * kLineUs * 1000), 0) << "the start of a 1260 us slot";
    EXPECT_EQ(which_frame(0, l, src->last_pair().left_roi), which_frame(1, r, src->last_pair().right_roi));
  }
  EXPECT_EQ(windowed, 20);
  // A taller region lowers the left camera's bound (60 rows: 2520 us, 396.8 fps).
  src->set_rois(cv::Rect(16, 8, 40, 60), cv::Rect(0, 8, kSize.width, 60));
  EXPECT_NEAR(src->current_fps(), 1e6 / (60 * kLineUs), 0.01);
  src->set_rois(cv::Rect({0, 0}, kSize), cv::Rect({0, 0}, kSize));
  EXPECT_EQ(src->current_fps(), kFps);
  EXPECT_EQ(src->stats().rate_changes, 3);
}

TEST_F(LiveCapture, ARefusedRegionRateIsAClearErrorAtStart) {
  auto cams = serve({}, "region-rate-refused.log");
  CaptureOptions o = options();
  o.roi_fps = 1500;  // above the fake camera's 1000 fps, even at its smallest region
  try {
    open_aravis("aravis:127.0.0.1,127.0.0.2", o);
    ADD_FAILURE() << "a region rate of 1500 fps was accepted";
  } catch (const RegionRateError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera '127.0.0.1'"));
    EXPECT_THAT(e.what(), HasSubstr("1500 fps"));
    EXPECT_THAT(e.what(), HasSubstr("1000 fps"));
  }
  o.roi_fps = -5;
  EXPECT_THROW(open_aravis("aravis:127.0.0.1,127.0.0.2", o), RegionRateError);
  o.roi_fps = 400;
  o.trigger = TriggerMode::kSoftware;
  EXPECT_THROW(open_aravis("aravis:127.0.0.1,127.0.0.2", o), RegionRateError);
  // The cameras are free again: the same options with a rate they take open them.
  o.trigger = TriggerMode::kFreeRunning;
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  EXPECT_EQ(src->current_fps(), kFps);
  read_checked(*src, 5);
}

TEST_F(LiveCapture, LostPacketsMakeIncompleteFramesThatAreNeverReturned) {
  auto cams = serve({"--lost-packet-ratio", "0.03"}, "lossy.log");
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", options());
  read_checked(*src, 40);  // every pair returned is whole and matching
  const auto s = src->stats();
  const int64_t incomplete = s.cameras[0].incomplete + s.cameras[1].incomplete;
  EXPECT_GT(incomplete, 0);
  EXPECT_EQ(s.dropped_for(FrameDrop::kIncomplete), incomplete);
  int64_t by_status = 0;
  for (const auto& c : s.cameras)
    for (const auto& [name, n] : c.incomplete_by_status) by_status += n;
  EXPECT_EQ(by_status, incomplete);
}

TEST_F(LiveCapture, ACameraThatDisappearsIsReportedAndReconnected) {
  auto left = serve({"--only", "left"}, "left1.log");
  auto right = serve({"--only", "right"}, "right.log");
  CaptureOptions o = options();
  o.lost_after_ms = 300;
  o.reconnect_every_ms = 200;
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  read_checked(*src, 10);

  left->stop(SIGKILL);
  ASSERT_TRUE(reads_until_lost(*src, 0)) << "the killed camera was never reported";
  cv::Mat l, r;
  io::FrameInfo info;
  auto s = src->stats();
  EXPECT_EQ(s.cameras[0].disconnects, 1);
  EXPECT_FALSE(s.cameras[0].last_error.empty());
  // Killed, it fell silent or its control channel broke: one of the named causes, not an error.
  ASSERT_EQ(s.cameras[0].disconnects_by_cause.size(), 1U);
  const auto& [cause, times] = *s.cameras[0].disconnects_by_cause.begin();
  EXPECT_EQ(times, 1);
  EXPECT_TRUE(cause == "control channel lost" || cause == "no frame for 300 ms") << cause;
  EXPECT_TRUE(s.cameras[1].connected);
  // While it is away nothing pairs: the right camera's frames are counted as partner_lost.
  const int64_t paired_before = s.paired;
  for (int k = 0; k < 5; ++k) EXPECT_EQ(src->poll(l, r, info, 100), AravisSource::PollResult::kTimeout);
  s = src->stats();
  EXPECT_EQ(s.paired, paired_before);
  EXPECT_GT(s.dropped_for(FrameDrop::kPartnerLost), 0);

  left = serve({"--only", "left"}, "left2.log");
  const auto end = Clock::now() + std::chrono::seconds(15);
  std::optional<AravisSource::PollResult> got;
  while (Clock::now() < end) {
    got = src->poll(l, r, info, 200);
    if (*got == AravisSource::PollResult::kPair) break;
  }
  ASSERT_EQ(got, AravisSource::PollResult::kPair)
      << "no pair after the camera came back: " << src->stats().cameras[0].last_error;
  s = src->stats();
  EXPECT_TRUE(s.cameras[0].connected);
  EXPECT_EQ(s.cameras[0].reconnects, 1);
  read_checked(*src, 10);
}

// A camera that comes back while a region is held is configured at the full-frame rate, then set to
// the region rate its partner runs at.
TEST_F(LiveCapture, AReconnectedCameraTakesTheRegionRateAgain) {
  auto left = serve({"--only", "left"}, "rate-left1.log");
  auto right = serve({"--only", "right"}, "rate-right.log");
  CaptureOptions o = options();
  o.roi_fps = 500;
  o.lost_after_ms = 300;
  o.reconnect_every_ms = 200;
  auto src = open_aravis("aravis:127.0.0.1,127.0.0.2", o);
  read_checked(*src, 5);
  const cv::Rect left_roi(16, 8, 40, 30), right_roi(0, 8, kSize.width, 30);
  src->set_rois(left_roi, right_roi);
  EXPECT_EQ(src->current_fps(), 500);

  left->stop(SIGKILL);
  ASSERT_TRUE(reads_until_lost(*src, 0)) << "the killed camera was never reported";
  left = serve({"--only", "left"}, "rate-left2.log");
  cv::Mat l, r;
  io::FrameInfo info;
  const auto end = Clock::now() + std::chrono::seconds(15);
  int windowed = 0, off_grid = 0;
  while (windowed < 20 && Clock::now() < end) {
    if (src->poll(l, r, info, 200) != AravisSource::PollResult::kPair) continue;
    if (src->last_pair().left_roi != left_roi) continue;
    ++windowed;
    EXPECT_EQ(info.left_timestamp_ns, info.right_timestamp_ns);
    EXPECT_EQ(info.left_timestamp_ns % 2'000'000, 0) << "the start of a 2 ms slot";
    off_grid += info.left_timestamp_ns % 5'000'000 != 0;
    EXPECT_EQ(which_frame(0, l, src->last_pair().left_roi), which_frame(1, r, src->last_pair().right_roi));
  }
  ASSERT_EQ(windowed, 20) << "no windowed pairs after the camera came back: "
                          << src->stats().cameras[0].last_error;
  EXPECT_GE(off_grid, 5) << "the cameras are not at 500 fps (at 200 fps every timestamp is on the 5 ms grid)";
  const auto s = src->stats();
  EXPECT_EQ(s.cameras[0].reconnects, 1);
  EXPECT_EQ(src->current_fps(), 500);
  ASSERT_EQ(s.rates.size(), 2u);
  EXPECT_EQ(s.rates[1].times_set, 2) << "set again for the camera that came back";
  EXPECT_NEAR(s.rates[1].taken[0], 500, 1e-6);
}

TEST_F(LiveCapture, AMissingCameraIsAClearErrorAtStart) {
  auto cams = serve({"--only", "left"}, "missing.log");
  try {
    open_aravis("aravis:127.0.0.1,127.0.0.3", options());
    ADD_FAILURE() << "opened a camera that does not exist";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera '127.0.0.3'"));
  }
  try {
    open_aravis("aravis:no-such-camera,127.0.0.1", options());
    ADD_FAILURE() << "opened a camera that does not exist";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera 'no-such-camera'"));
    EXPECT_THAT(e.what(), HasSubstr("not found"));
  }
}

TEST_F(LiveCapture, ARefusedFrameRateIsAClearErrorAtStart) {
  auto cams = serve({}, "rate.log");
  CaptureOptions o = options();
  o.fps = 5000;  // the fake camera runs at 1000 fps at most
  try {
    open_aravis("aravis:127.0.0.1,127.0.0.2", o);
    ADD_FAILURE() << "5000 fps was accepted";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera '127.0.0.1'"));
    EXPECT_THAT(e.what(), HasSubstr("5000 fps"));
  }
}

TEST_F(LiveCapture, ACameraWithoutMono8IsAClearErrorAtStart) {
  auto cams = serve({"--without-mono8"}, "mono16.log");
  try {
    open_aravis("aravis:127.0.0.1,127.0.0.2", options());
    ADD_FAILURE() << "a camera without Mono8 was accepted";
  } catch (const io::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera '127.0.0.1'"));
    EXPECT_THAT(e.what(), HasSubstr("Mono8"));
  }
}

TEST_F(LiveCapture, FakeCamerasCommandExitsCleanlyAndRejectsBadInput) {
  auto cams = serve({}, "signal.log");
  EXPECT_THAT(cams->output(), HasSubstr("127.0.0.1"));
  EXPECT_THAT(cams->output(), HasSubstr("127.0.0.2"));
  EXPECT_EQ(cams->stop(SIGTERM), 143) << "a clean end by SIGTERM: 128 + 15, as every command";
  EXPECT_THAT(cams->output(), HasSubstr("stopped"));

  const std::string bin = headtrack::test::headtrack_binary().string();
  auto r =
      headtrack::test::run_command(bin + " fake-cameras --recording " + (dir_->path() / "nope").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("--recording"));
  r = headtrack::test::run_command(bin + " fake-cameras --recording " + recording().string() +
                                   " --left-address 127.0.0.1 --right-address 127.0.0.1");
  EXPECT_EQ(r.status, 2);  // a usage error
  EXPECT_THAT(r.output, HasSubstr("two addresses"));
  r = headtrack::test::run_command(bin + " fake-cameras --recording " + recording().string() +
                                   " --left-address 10.1.2.3");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.output, HasSubstr("10.1.2.3"));
}

}  // namespace
}  // namespace headtrack::capture
