#include "engine/view/live_view.hpp"

#include <fmt/format.h>

#include <pthread.h>
#include <sched.h>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string_view>
#include <vector>

#include "engine/flow/session.hpp"

namespace headtrack::engine::view {

namespace {

constexpr int kIndex = 3;

// The nearest-rank p50 and p99 of v (reordered); (-1, -1) when empty. Two selections, not a sort (up to
// kHistory values a stage, every display period, on the encoder's thread).
std::pair<double, double> p50_p99(std::vector<float>& v) {
  if (v.empty()) return {-1, -1};
  const auto rank = [&](double q) {
    const auto i = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
    return std::min(i, v.size() - 1);
  };
  const size_t i50 = rank(0.50), i99 = rank(0.99);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i50), v.end());
  const double p50 = v[i50];
  std::nth_element(v.begin() + static_cast<std::ptrdiff_t>(i50), v.begin() + static_cast<std::ptrdiff_t>(i99),
                   v.end());
  return {p50, static_cast<double>(v[i99])};
}

// A state JSON ends with "finished":false}; the run's end turns it to true.
void mark_finished(std::string& state) {
  const std::string_view tail = ",\"finished\":false}";
  if (state.size() > tail.size() && std::string_view(state).substr(state.size() - tail.size()) == tail)
    state.replace(state.size() - tail.size(), tail.size(), ",\"finished\":true}");
}

}  // namespace

LiveView::LiveView(const ViewOptions& options, SceneInfo scene)
    : options_(options), scene_(std::move(scene)), info_(view::info_json(scene_)) {
  if (!(options_.display_fps > 0)) throw std::invalid_argument("the view's display rate must be > 0");
  if (options_.max_image_width < 1) throw std::invalid_argument("the view's image width must be >= 1");
  period_ns_ = static_cast<int64_t>(1e9 / options_.display_fps);
  // The slots' images, allocated and written once here: the tracker's copies reuse them (a first copy
  // into fresh memory page-faults: up to 2 ms seen at 640x480 on the loaded machine).
  if (!scene_.image.empty()) {
    for (Snapshot& s : slots_) {
      s.left.create(scene_.image, CV_8U);
      s.right.create(scene_.image, CV_8U);
      s.left.setTo(0);
      s.right.setTo(0);
    }
  }
  encoder_thread_ = std::thread([this] { encoder(); });
  try {
    server_ = std::make_unique<Server>(options_.address, *this);
  } catch (...) {
    stop_.store(true);
    wake_.fetch_add(1);
    wake_.notify_one();
    encoder_thread_.join();
    throw;
  }
}

LiveView::~LiveView() {
  server_.reset();  // no request reads the published frames any more
  stop_.store(true);
  wake_.fetch_add(1);
  wake_.notify_one();
  encoder_thread_.join();
}

void LiveView::on_frame(const flow::FrameWork& w, bool last) noexcept {
  offered_.fetch_add(1, std::memory_order_relaxed);
  const track::Pose& p = w.pose;
  const int64_t now = steady_now_ns();
  ++frames_;
  located_ += p.located;
  tracking_ += p.mode == headtrack::Mode::kTrack;
  if (p.valid)
    trail_.push({now, static_cast<float>(p.smoothed_mm.x), static_cast<float>(p.smoothed_mm.y),
                 static_cast<float>(p.smoothed_mm.z)});
  LatencyPoint lp;
  lp.t_ns = now;
  lp.camera_ns = w.info.left_timestamp_ns;
  for (size_t i = 0; i < kStageCount; ++i) {
    const auto d = w.record.stage_ns(stage_at(i));
    lp.stage_us[i] = d ? static_cast<float>(*d) / 1e3F : -1.0F;
  }
  if (w.record.arrival_ns != kNoTime && w.record.output_ns != kNoTime)
    lp.end_to_end_us = static_cast<float>(w.record.output_ns - w.record.arrival_ns) / 1e3F;
  latency_.push(lp);

  if (last || !taken_any_ || now - last_taken_ns_ >= period_ns_) {
    taken_any_ = true;
    last_taken_ns_ = now;
    Snapshot& s = slots_[static_cast<size_t>(back_)];
    // copyTo reuses the slot's buffers (allocated at the frames' size by the constructor):
    // nothing is allocated here.
    // A window-only frame (issue 19) holds only the tracker's windows: the rest is computed for the view.
    w.left.require(0, cv::Rect(cv::Point(0, 0), w.left.level[0].size()));
    w.right.require(0, cv::Rect(cv::Point(0, 0), w.right.level[0].size()));
    // A plain copy: at 640x480 15 us CPU an image against 47 us for cv::resize's 2x area reduction
    // (bench_pipeline view_tap): the reduction for the page is the encoder's.
    w.left.level[0].copyTo(s.left);
    w.right.level[0].copyTo(s.right);
    s.pose = p;
    s.has_previous = seen_ >= 1;
    s.has_before = seen_ >= 2;
    s.previous = previous_;
    s.before = before_;
    s.t_ns = now;
    s.last = last;
    s.frames = frames_;
    s.located = located_;
    s.tracking = tracking_;
    s.trail = trail_;
    s.latency = latency_;
    const int old = middle_.exchange(back_ | kDirty, std::memory_order_acq_rel);
    if ((old & kDirty) != 0) overwritten_.fetch_add(1, std::memory_order_relaxed);
    back_ = old & kIndex;
    taken_.fetch_add(1, std::memory_order_relaxed);
    wake_.fetch_add(1, std::memory_order_release);
    wake_.notify_one();
  }
  before_ = previous_;
  previous_ = p;
  seen_ = std::min(seen_ + 1, 2);
}

int LiveView::reduction(int width) const {
  int r = 1;
  while (width / r > options_.max_image_width) r *= 2;
  return r;
}

void LiveView::on_drop(DropReason reason) noexcept {
  dropped_[static_cast<size_t>(reason)].fetch_add(1, std::memory_order_relaxed);
}

void LiveView::on_end() noexcept {
  // The page is told the run ended once the run's last frame is on it: the newest published state says
  // "finished" when every frame taken is published or overwritten; otherwise the encoder marks the
  // state of the last one when it publishes it (a state marked earlier would show a frame before the
  // last as the run's end).
  std::lock_guard lock(mutex_);
  finished_.store(true);
  if (!published_.empty() && all_published()) mark_finished(published_.newest().state);
  published_cv_.notify_all();
}

void LiveView::encoder() {
  lower_this_thread_priority(options_.idle_priority);
  pthread_setname_np(pthread_self(), "headtrack-view");  // for top and perf
  // An image as the page gets it: a copy, reduced by 2, 4, ... (area average) when wider than
  // max_image_width; its BMP is a copy too (about 9 us at 320x240; its JPEG would be 165 us).
  const auto shown = [this](const cv::Mat& image) {
    cv::Mat out;
    const int r = reduction(image.cols);
    if (r == 1)
      image.copyTo(out);
    else
      cv::resize(image, out, cv::Size(std::max(1, image.cols / r), std::max(1, image.rows / r)), 0, 0,
                 cv::INTER_AREA);
    return out;
  };
  uint64_t seen = 0;
  while (true) {
    wake_.wait(seen, std::memory_order_acquire);
    seen = wake_.load(std::memory_order_acquire);
    if (stop_.load()) return;
    if ((middle_.load(std::memory_order_acquire) & kDirty) == 0) continue;
    front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
    const Snapshot& s = slots_[static_cast<size_t>(front_)];
    Published out;
    // Between its steps (a reduction, the images: each tens of us at most) the encoder gives its core
    // back: a tracker thread that is runnable but not woken (TBB's workers yield while they wait for
    // work; a tick preempts) would otherwise wait out the encoder's whole slice, up to a 4 ms tick, even
    // at SCHED_IDLE (perf sched, bench/RESULTS.md).
    set_image(out, Side::kLeft, shown(s.left));
    sched_yield();
    set_image(out, Side::kRight, shown(s.right));
    sched_yield();
    {
      std::lock_guard lock(mutex_);
      out.seq = published_count_;
    }
    out.state = state_of(s, out.seq);
    std::lock_guard lock(mutex_);
    ++published_count_;
    if (finished_.load() && all_published()) mark_finished(out.state);
    published_.push(std::move(out));
    published_cv_.notify_all();
  }
}

std::string LiveView::state_of(const Snapshot& s, int64_t seq) const {
  const Windows w =
      windows_of(s.pose, s.has_previous ? &s.previous : nullptr, s.has_before ? &s.before : nullptr);
  const int64_t since = s.t_ns - static_cast<int64_t>(options_.history_s * 1e9);
  // The trail: positions of the last seconds, oldest first, at most kTrailPoints of them (every k-th
  // and the newest: the page draws a line, and a second of 1000 fps frames as text cost 0.4 ms here).
  const auto trail_at = [&](int k) -> const TrailPoint& {
    return s.trail.items[static_cast<size_t>((s.trail.head - s.trail.size + k + kHistory) % kHistory)];
  };
  int first = s.trail.size;
  for (int k = 0; k < s.trail.size; ++k)
    if (trail_at(k).t_ns >= since) {
      first = k;
      break;
    }
  const int in_window = s.trail.size - first;
  const int step = std::max(1, (in_window + kTrailPoints - 1) / kTrailPoints);
  std::string trail;
  trail.reserve(static_cast<size_t>(std::min(in_window, kTrailPoints + 1)) * 24);
  for (int k = first; k < s.trail.size; ++k) {
    if ((k - first) % step != 0 && k != s.trail.size - 1) continue;
    const TrailPoint& t = trail_at(k);
    fmt::format_to(std::back_inserter(trail), "{}[{:.1f},{:.1f},{:.1f}]", trail.empty() ? "" : ",", t.x, t.y,
                   t.z);
  }
  // Latency percentiles per stage and end to end over the same seconds; the frame rate out and the
  // cameras' rate (from their timestamps). The buffers are the encoder's, kept between frames.
  auto& per_stage = stage_scratch_;
  auto& e2e = e2e_scratch_;
  for (auto& v : per_stage) v.clear();
  e2e.clear();
  int64_t first_t = 0, last_t = 0, first_cam = 0, last_cam = 0, n = 0;
  for (int k = 0; k < s.latency.size; ++k) {
    const auto& l =
        s.latency.items[static_cast<size_t>((s.latency.head - s.latency.size + k + kHistory) % kHistory)];
    if (l.t_ns < since) continue;
    if (n == 0) {
      first_t = l.t_ns;
      first_cam = l.camera_ns;
    }
    last_t = l.t_ns;
    last_cam = l.camera_ns;
    ++n;
    for (size_t i = 0; i < kStageCount; ++i)
      if (l.stage_us[i] >= 0) per_stage[i].push_back(l.stage_us[i]);
    if (l.end_to_end_us >= 0) e2e.push_back(l.end_to_end_us);
  }
  std::string stages;
  for (size_t i = 0; i < kStageCount; ++i) {
    const auto [p50, p99] = p50_p99(per_stage[i]);
    if (p50 < 0) continue;
    stages += fmt::format("{}{{\"name\":\"{}\",\"p50_us\":{:.1f},\"p99_us\":{:.1f}}}",
                          stages.empty() ? "" : ",", stage_name(stage_at(i)), p50, p99);
  }
  const auto [e50, e99] = p50_p99(e2e);
  const double span_s = static_cast<double>(last_t - first_t) / 1e9;
  const double cam_span_s = static_cast<double>(last_cam - first_cam) / 1e9;
  const double out_fps = n > 1 && span_s > 0 ? static_cast<double>(n - 1) / span_s : 0;
  const double cam_fps = n > 1 && cam_span_s > 0 ? static_cast<double>(n - 1) / cam_span_s : 0;
  std::string dropped;
  int64_t dropped_total = 0;
  for (size_t i = 1; i < kDropReasonCount; ++i) {
    const int64_t d = dropped_[i].load(std::memory_order_relaxed);
    dropped_total += d;
    dropped += fmt::format("{}\"{}\":{}", i > 1 ? "," : "", drop_reason_name(static_cast<DropReason>(i)), d);
  }
  return fmt::format(
      "{{\"seq\":{},{},\"trail\":[{}],\"latency\":{{\"window_s\":{},\"frames\":{},\"stages\":[{}],"
      "\"end_to_end\":{{\"p50_us\":{:.1f},\"p99_us\":{:.1f}}}}},\"rate_fps\":{:.1f},\"camera_fps\":{:.1f},"
      "\"counts\":{{\"frames\":{},\"located\":{},\"tracking\":{},\"dropped\":{},\"dropped_by_reason\":{{{}}}}"
      "},"
      "\"last\":{},\"finished\":{}}}",
      seq, pose_json_members(s.pose, w), trail, options_.history_s, n, stages, e50, e99, out_fps, cam_fps,
      s.frames, s.located, s.tracking, dropped_total, dropped, s.last, false);
}

std::string LiveView::info_json() {
  return info_;
}

std::optional<std::string> LiveView::state_json(int64_t seq) {
  std::lock_guard lock(mutex_);
  return published_.state(seq);
}

std::shared_ptr<const std::string> LiveView::image(Side side, int64_t seq, ImageFormat format) {
  return published_image(published_, mutex_, side, seq, format, options_.jpeg_quality);
}

std::optional<int64_t> LiveView::wait_newer(int64_t after, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  published_cv_.wait_for(lock, timeout, [&] { return published_count_ - 1 > after || stop_.load(); });
  return published_count_ - 1;
}

LiveView::Counts LiveView::counts() const {
  std::lock_guard lock(mutex_);
  return {offered_.load(), taken_.load(), published_count_};
}

void LiveView::flush() {
  std::unique_lock lock(mutex_);
  published_cv_.wait(lock, [&] { return all_published(); });
}

bool LiveView::all_published() const {
  return published_count_ + overwritten_.load() >= taken_.load();
}

std::function<std::shared_ptr<flow::FrameTap>(flow::Session&)> live_view_tap(
    const ViewOptions& options, std::shared_ptr<LiveView>* view) {
  return [options, view](flow::Session& session) -> std::shared_ptr<flow::FrameTap> {
    SceneInfo scene = scene_info(session.rig(), session.tracker().config(), session.profile().face,
                                 session.source().size());
    scene.source = session.source().describe();
    scene.user = session.profile().user;
    scene.cameras = session.is_live();
    scene.fps = session.source().fps();
    scene.frames = session.expected_frames();
    auto v = std::make_shared<LiveView>(options, std::move(scene));
    if (view != nullptr) *view = v;
    return v;
  };
}

}  // namespace headtrack::engine::view
