#include "profiling/latency_probe.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <opencv2/core.hpp>
#include <random>
#include <thread>

#include "engine/core/latency_record.hpp"
#include "engine/flow/bodies.hpp"

namespace headtrack::profiling {

namespace {

constexpr const char* kSide[2] = {"left", "right"};

double ms(int64_t ns) {
  return static_cast<double>(ns) / 1e6;
}

double median(std::vector<float> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : (static_cast<double>(v[n / 2 - 1]) + v[n / 2]) / 2;
}

std::string summary_line(const char* name, const char* what, const Summary& s) {
  if (s.count == 0) return fmt::format("  {:<13} none ({})\n", name, what);
  return fmt::format(
      "  {:<13} median {:.2f} ms, p90 {:.2f}, p99 {:.2f}, min {:.2f}, max {:.2f}, mean {:.2f} ms, {} flips "
      "({})\n",
      name, ms(s.p50), ms(s.p90), ms(s.p99), ms(s.min), ms(s.max), s.mean / 1e6, s.count, what);
}

std::string summary_yaml(const char* name, const Summary& s) {
  return fmt::format(
      "{}:\n  count: {}\n  median: {:.3f}\n  p90: {:.3f}\n  p99: {:.3f}\n  min: {:.3f}\n  max: {:.3f}\n  "
      "mean: "
      "{:.3f}\n",
      name, s.count, ms(s.p50), ms(s.p90), ms(s.p99), ms(s.min), ms(s.max), s.mean / 1e6);
}

}  // namespace

// The mean brightness of the central `region` of `m`, over at most 64 of its rows (the reading thread
// computes it for every pair: a few microseconds whatever the image size).
float central_level(const cv::Mat& m, double region) {
  const int rw = std::max(1, static_cast<int>(m.cols * region)),
            rh = std::max(1, static_cast<int>(m.rows * region));
  const int x0 = (m.cols - rw) / 2, y0 = (m.rows - rh) / 2;
  const int step = std::max(1, rh / 64);
  double sum = 0;
  int64_t n = 0;
  for (int y = y0; y < y0 + rh; y += step) {
    const uint8_t* row = m.ptr<uint8_t>(y) + x0;
    uint32_t s = 0;
    for (int x = 0; x < rw; ++x) s += row[x];
    sum += s;
    n += rw;
  }
  return static_cast<float>(sum / static_cast<double>(n));
}

// The session's tap: every pair's brightness and times, as read and as output, handed to the probe's
// thread through a short lock (the probe takes them every millisecond or so).
class LatencyProbe::Tap final : public engine::flow::FrameTap {
 public:
  explicit Tap(double region) : region_(region) { samples_.reserve(kMaxPending); }

  void on_read(const engine::flow::FrameWork& w) noexcept override { add(w, false); }
  void on_frame(const engine::flow::FrameWork& w, bool) noexcept override { add(w, true); }
  void on_drop(engine::DropReason) noexcept override {}
  void on_end() noexcept override { ended_.store(true); }

  // The pairs since the last call, in the order they came.
  void take(std::vector<ProbeSample>& out) {
    out.clear();
    std::lock_guard lock(mutex_);
    out.swap(samples_);
    samples_.reserve(kMaxPending);
  }
  bool ended() const { return ended_.load(); }

 private:
  void add(const engine::flow::FrameWork& w, bool output) noexcept {
    if (w.raw_left.empty() || w.raw_right.empty() || w.raw_left.type() != CV_8UC1 ||
        w.raw_right.type() != CV_8UC1)
      return;
    ProbeSample s;
    s.frame_id = w.info.frame_id;
    s.output = output;
    s.arrival_ns = w.record.end_ns[engine::index_of(engine::Stage::capture)];
    s.output_ns = output ? w.record.output_ns : 0;
    s.level[0] = central_level(w.raw_left, region_);
    s.level[1] = central_level(w.raw_right, region_);
    std::lock_guard lock(mutex_);
    if (samples_.size() < kMaxPending) samples_.push_back(s);
  }

  static constexpr size_t kMaxPending = 1 << 16;
  double region_;
  std::mutex mutex_;
  std::vector<ProbeSample> samples_;
  std::atomic<bool> ended_{false};
};

FlipDetector::FlipDetector(const ProbeLevels& levels) : levels_(levels) {}

double FlipDetector::scaled(int side, float level) const {
  const double b = levels_.black[side], w = levels_.white[side];
  return (level - b) / (w - b);
}

void FlipDetector::command(const ProbeFlip& flip) {
  flip_ = flip;
  pending_ = true;
}

bool FlipDetector::shows(const ProbeSample& s) const {
  const double l = scaled(0, s.level[0]), r = scaled(1, s.level[1]);
  return flip_.white ? std::min(l, r) > 0.5 : std::max(l, r) < 0.5;
}

bool FlipDetector::feed(const ProbeSample& s) {
  if (!s.output) {
    last_ = s;
    have_last_ = true;
  }
  // A pair in memory before the command cannot show it.
  if (!pending_ || s.arrival_ns <= flip_.commanded_ns || !shows(s)) return false;
  if (!s.output && flip_.input_ns < 0) {
    flip_.frame_id = s.frame_id;
    flip_.input_ns = s.arrival_ns - flip_.commanded_ns;
    flip_.level[0] = s.level[0];
    flip_.level[1] = s.level[1];
  } else if (s.output && flip_.end_to_end_ns < 0) {
    flip_.output_frame_id = s.frame_id;
    flip_.end_to_end_ns = s.output_ns - flip_.commanded_ns;
  }
  if (flip_.input_ns < 0 || flip_.end_to_end_ns < 0) return false;
  flip_.seen = true;
  pending_ = false;
  return true;
}

bool FlipDetector::settled(bool white) const {
  if (!have_last_) return false;
  const double l = scaled(0, last_.level[0]), r = scaled(1, last_.level[1]);
  return white ? std::min(l, r) > 0.75 : std::max(l, r) < 0.25;
}

LatencyProbe::LatencyProbe(const ProbeOptions& options) : o_(options) {
  if (o_.flips < 1) throw std::invalid_argument("latency probe: flips must be at least 1");
  if (o_.interval_ms < 1 || o_.settle_ms < 1 || o_.timeout_ms < 1)
    throw std::invalid_argument("latency probe: interval, settle and timeout must be at least 1 ms");
  if (!(o_.region > 0 && o_.region <= 1))
    throw std::invalid_argument("latency probe: the region must be a fraction above 0, at most 1");
  if (!(o_.min_contrast > 0)) throw std::invalid_argument("latency probe: the contrast must be positive");
  tap_ = std::make_shared<Tap>(o_.region);
}

LatencyProbe::~LatencyProbe() = default;

std::function<std::shared_ptr<engine::flow::FrameTap>(engine::flow::Session&)> LatencyProbe::tap() {
  return [t = tap_](engine::flow::Session&) -> std::shared_ptr<engine::flow::FrameTap> { return t; };
}

void LatencyProbe::request_stop() {
  stop_.store(true);
}

ProbeReport LatencyProbe::run(engine::flow::Session& session, ProbeDisplay& display) {
  if (!session.is_live())
    throw ProbeError("the latency probe needs live cameras (--input NAME:LEFT,RIGHT), not " +
                     session.source().describe());
  ProbeReport report;
  std::exception_ptr session_error;
  std::atomic<bool> session_over{false};
  std::thread runner([&] {
    try {
      report.session = session.run();
    } catch (...) {
      session_error = std::current_exception();
    }
    session_over.store(true);
  });
  const auto finish = [&] {
    session.request_stop();
    runner.join();
  };
  try {
    auto say = [&](const std::string& line) {
      if (o_.log) o_.log(line);
    };
    std::vector<ProbeSample> batch;
    // Takes the pairs that came until `until` (steady ns) or until `done` says so, handing each to
    // `each`; false when the probe was stopped.
    const auto pump = [&](int64_t until, const auto& each, const auto& done) {
      while (true) {
        tap_->take(batch);
        for (const ProbeSample& s : batch) each(s);
        if (done()) return true;
        if (stop_.load()) return false;
        if ((tap_->ended() || session_over.load()) && batch.empty())
          throw ProbeError("the cameras stopped delivering frames (the session ended)");
        if (engine::steady_now_ns() >= until) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    };
    const auto never = [] { return false; };
    const auto ms_ns = [](int64_t m) { return m * 1'000'000; };

    // Frames first (cameras take a moment to start).
    bool any = false;
    pump(
        engine::steady_now_ns() + ms_ns(10'000), [&](const ProbeSample&) { any = true; },
        [&] { return any; });
    if (!any) {
      if (stop_.load()) return report;
      throw ProbeError("no frames from the cameras in 10 s");
    }

    // The black and the white level: the median of each image's level over the second half of settle.
    FlipDetector detector(report.levels);  // levels set below; until then only the last pair matters
    int64_t flip_id = 0;
    for (const bool white : {false, true}) {
      const int64_t t = engine::steady_now_ns();
      display.show(++flip_id, white, t);
      std::vector<float> l, r;
      const int64_t from = t + ms_ns(o_.settle_ms) / 2;
      if (!pump(
              t + ms_ns(o_.settle_ms),
              [&](const ProbeSample& s) {
                if (s.output || s.arrival_ns < from) return;
                l.push_back(s.level[0]);
                r.push_back(s.level[1]);
              },
              never))
        return report;
      if (l.empty()) throw ProbeError(fmt::format("no frames from the cameras in {} ms", o_.settle_ms));
      (white ? report.levels.white : report.levels.black)[0] = median(l);
      (white ? report.levels.white : report.levels.black)[1] = median(r);
    }
    for (int side = 0; side < 2; ++side) {
      const double b = report.levels.black[side], w = report.levels.white[side];
      if (w - b < o_.min_contrast)
        throw ProbeError(fmt::format(
            "the {} camera does not see the square change: black level {:.1f}, white level {:.1f} (at "
            "least {:g} gray levels apart needed): point both cameras at the page, close enough that it "
            "fills their view, with a fixed exposure that neither the black nor the white saturates",
            kSide[side], b, w, o_.min_contrast));
    }
    say(fmt::format("levels: left black {:.1f} white {:.1f}, right black {:.1f} white {:.1f}",
                    report.levels.black[0], report.levels.white[0], report.levels.black[1],
                    report.levels.white[1]));
    detector = FlipDetector(report.levels);
    const auto feed = [&](const ProbeSample& s) { detector.feed(s); };

    std::mt19937_64 rng(o_.seed);
    std::uniform_int_distribution<int64_t> gap(ms_ns(o_.interval_ms), ms_ns(o_.interval_ms) * 3 / 2);
    bool white = true;  // what the display shows
    int64_t last = engine::steady_now_ns();
    for (int i = 1; i <= o_.flips; ++i) {
      // The interval, then the old level seen (the hysteresis), within the timeout after it.
      const int64_t due = last + gap(rng);
      if (!pump(due, feed, never)) break;
      if (!pump(due + ms_ns(o_.timeout_ms), feed, [&] { return detector.settled(white); })) break;
      if (!detector.settled(white))
        throw ProbeError(fmt::format(
            "flip {}: the image did not settle at the {} level within {} ms (the cameras' exposure or the "
            "monitor's brightness changing?)",
            i, white ? "white" : "black", o_.timeout_ms));
      white = !white;
      ProbeFlip f;
      f.flip = i;
      f.white = white;
      f.commanded_ns = engine::steady_now_ns();
      detector.command(f);
      display.show(++flip_id, white, f.commanded_ns);
      if (!pump(f.commanded_ns + ms_ns(o_.timeout_ms), feed, [&] { return !detector.pending(); })) break;
      if (detector.pending()) {
        report.flips.push_back(detector.flip());  // what was seen of it
        detector.give_up();
        if (++report.missed > o_.max_missed)
          throw ProbeError(fmt::format("{} flips not seen within {} ms: do the cameras see the square?",
                                       report.missed, o_.timeout_ms));
      } else {
        report.flips.push_back(detector.flip());
      }
      last = engine::steady_now_ns();
      if (i % 10 == 0 || i == o_.flips) say(fmt::format("flip {} of {}", i, o_.flips));
    }
    // The display's reports of the last flips come a little later.
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  } catch (...) {
    finish();
    if (session_error) std::rethrow_exception(session_error);
    throw;
  }
  finish();
  if (session_error) std::rethrow_exception(session_error);

  std::vector<int64_t> input, e2e, page;
  for (ProbeFlip& f : report.flips) {
    if (const auto shown = display.shown_ns(f.flip + 2)) f.page_ns = *shown - f.commanded_ns;
    if (f.seen) ++report.seen;
    if (f.seen && f.output_frame_id != f.frame_id) ++report.dropped_first;
    if (f.input_ns >= 0) input.push_back(f.input_ns);
    if (f.end_to_end_ns >= 0) e2e.push_back(f.end_to_end_ns);
    if (f.page_ns >= 0) page.push_back(f.page_ns);
  }
  report.input = summarize(std::move(input));
  report.end_to_end = summarize(std::move(e2e));
  report.page = summarize(std::move(page));
  if (const auto* live = session.live()) report.camera_fps = live->current_fps();
  return report;
}

std::string ProbeReport::text() const {
  std::string s = fmt::format("latency probe: {} flips, {} seen, {} missed; cameras at {:g} fps\n",
                              flips.size(), seen, missed, camera_fps);
  s += fmt::format("  levels: left black {:.1f} white {:.1f}, right black {:.1f} white {:.1f}\n",
                   levels.black[0], levels.white[0], levels.black[1], levels.white[1]);
  s += summary_line("input", "flip commanded -> first pair showing it in memory", input);
  s += summary_line("end to end", "flip commanded -> first pose showing it sent", end_to_end);
  s += summary_line("page", "flip commanded -> the page reported drawing it", page);
  if (dropped_first > 0)
    s += fmt::format(
        "  in {} flips the first pair showing it was dropped at the head (the tracker busy): their end to "
        "end "
        "is the next pair's\n",
        dropped_first);
  s += "  thesis (5.3.6): input latency 73.5 +- 10 ms, end to end 82.5 ms\n";
  return s;
}

std::string ProbeReport::csv() const {
  std::string s =
      "flip,colour,seen,frame,output_frame,input_ms,end_to_end_ms,page_ms,left_level,right_level\n";
  const auto cell = [](int64_t ns) { return ns < 0 ? std::string() : fmt::format("{:.3f}", ms(ns)); };
  for (const ProbeFlip& f : flips)
    s += fmt::format("{},{},{},{},{},{},{},{},{:.2f},{:.2f}\n", f.flip, f.white ? "white" : "black",
                     f.seen ? 1 : 0, f.frame_id, f.output_frame_id, cell(f.input_ns), cell(f.end_to_end_ns),
                     cell(f.page_ns), f.level[0], f.level[1]);
  return s;
}

std::string ProbeReport::yaml() const {
  std::string s =
      "# headtrack latency-probe (thesis 5.3.6, Sandin's method); times in ms from each flip's command\n";
  s += fmt::format("flips: {}\nseen: {}\nmissed: {}\nfirst_pair_dropped: {}\ncamera_fps: {:g}\n",
                   flips.size(), seen, missed, dropped_first, camera_fps);
  s += fmt::format(
      "levels:\n  left: {{black: {:.2f}, white: {:.2f}}}\n  right: {{black: {:.2f}, white: {:.2f}}}\n",
      levels.black[0], levels.white[0], levels.black[1], levels.white[1]);
  s += summary_yaml("input_latency_ms", input);
  s += summary_yaml("end_to_end_ms", end_to_end);
  s += summary_yaml("page_ms", page);
  s += "thesis:\n  input_latency_ms: 73.5\n  input_latency_sd_ms: 10\n  end_to_end_ms: 82.5\n";
  return s;
}

}  // namespace headtrack::profiling
