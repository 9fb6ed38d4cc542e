// Google Benchmark program for the whole pipeline (issue 5): replay throughput and processing latency
// (per frame, arrival to output, from the latency records) at 320x240 and 640x480, in tracking and in
// recognition mode, the flow graph against the serial runner in the same run, and ratios against the
// thesis (100 fps tracking, 9.2 fps recognition, 9 ms processing, at 320x240).
//
//   bench_pipeline [--results=bench/RESULTS.md] [--work=DIR] [Google Benchmark flags]
//
// The recordings are simulated and the user trained once at start-up (headtrack simulate / train, the
// real face of ../shared/data when present, else a synthetic blob face), then preloaded into memory
// (MemorySource) so no file decoding is measured. Recognition mode is the tracker with a recognition
// threshold of 0 %: no window ever passes, so every frame runs both recognizers over every level (the
// thesis's recognition cost). --results writes the table of medians into the file between
// <!-- bench-pipeline:begin --> and <!-- bench-pipeline:end --> (the rest of the file is kept).
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/flow/bodies.hpp"
#include "engine/flow/graph_runner.hpp"
#include "engine/flow/memory_source.hpp"
#include "profiling/machine.hpp"
#include "sim/simulation.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/tracker.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

void run_or_throw(const std::string& command) {
  const std::string c = command + " > /dev/null 2>&1";
  if (std::system(c.c_str()) != 0) throw std::runtime_error("bench_pipeline: failed: " + command);
}

fs::path write_blob_face(const fs::path& dir) {
  cv::Mat img(120, 100, CV_8U);
  cv::RNG rng(7);
  rng.fill(img, cv::RNG::UNIFORM, 10, 40);
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const double r2 = (x - 49.5) * (x - 49.5) + (y - 59.5) * (y - 59.5);
      const double v =
          200.0 * std::exp(-r2 / (2 * 12.0 * 12.0)) + 15.0 * std::sin(x * 0.7) * std::cos(y * 0.5);
      if (v > 1) img.at<uchar>(y, x) = cv::saturate_cast<uchar>(v + 20);
    }
  }
  const fs::path file = dir / "blob_face.png";
  cv::imwrite(file.string(), img);
  return file;
}

// One image size's material: the test recording in memory, the rig and the trained profile.
struct Material {
  std::unique_ptr<engine::flow::MemorySource> frames;
  std::unique_ptr<track::Rig> rig;
  track::Profile profile;
  std::string target;
};

fs::path g_work;
std::map<int, Material> g_material;  // by width

Material& material(int width) {
  auto it = g_material.find(width);
  if (it != g_material.end()) return it->second;
  const int height = width * 3 / 4;
  const fs::path dir = g_work / std::to_string(width);
  fs::create_directories(dir);
  const std::string bin = q(HEADTRACK_BINARY);
  const std::string size = fmt::format(" --size {}x{} --noise 1 ", width, height);
  const char* data_env = std::getenv("HEADTRACK_DATA");
  const fs::path data = data_env != nullptr ? fs::path(data_env) : fs::path(HEADTRACK_DATA_DEFAULT);
  Material m;
  std::string train_target, test_target;
  if (fs::exists(data / "SOURCES.md")) {
    train_target = " --data " + q(data) + " --target video";
    test_target = " --data " + q(data) + " --target video:600";
    m.target = "the franck.mp4 face (shared data)";
  } else {
    train_target = test_target = " --target image:" + write_blob_face(dir).string() + "@0,0,100,120";
    m.target = "a synthetic blob face (no shared data)";
  }
  if (!fs::exists(dir / "train")) {
    run_or_throw(bin + " simulate --out " + q(dir / "train.part") + train_target + size +
                 "--trajectory training --frames 512 --seed 1");
    fs::rename(dir / "train.part", dir / "train");
  }
  if (!fs::exists(dir / "test")) {
    run_or_throw(bin + " simulate --out " + q(dir / "test.part") + test_target + size +
                 "--trajectory sweep-x --frames 200 --seed 2");
    fs::rename(dir / "test.part", dir / "test");
  }
  if (!fs::exists(dir / "profiles" / "bench")) {
    run_or_throw(bin + " train --input " + q(dir / "train") + " --user bench --profiles " +
                 q(dir / "profiles") + " --frames 512 --ellipse-left " +
                 sim::first_target_ellipse(dir / "train"));
  }
  auto file = io::open_source((dir / "test").string());
  m.frames = std::make_unique<engine::flow::MemorySource>(*file);
  m.rig = std::make_unique<track::Rig>(
      track::open_rig((dir / "test").string(), file->size(), std::nullopt, std::nullopt));
  m.profile = track::load_profile(dir / "profiles", "bench", m.rig->id);
  return g_material.emplace(width, std::move(m)).first->second;
}

enum class Runner { serial, graph };

struct Case {
  int width;
  bool recognition;
  Runner runner;
  int tokens;
  int repeat;  // passes over the 200 frames per iteration
};

void bm_pipeline(benchmark::State& state, Case c) {
  Material& m = material(c.width);
  track::TrackerConfig config;
  if (c.recognition) config.recognition_threshold = 0.0;
  engine::flow::MemorySource& frames = *m.frames;
  const int64_t per_iteration = frames.loaded() * c.repeat;
  std::vector<int64_t> latency;
  latency.reserve(static_cast<size_t>(per_iteration));
  int64_t tracked = 0, total = 0, frames_done = 0;
  double seconds = 0;
  std::vector<int64_t> all_latency, track_latency;
  track_latency.reserve(static_cast<size_t>(per_iteration) * 8);
  for (auto _ : state) {
    track::Tracker tracker(m.profile, config, m.rig->rectification.Q, frames.size());
    latency.clear();
    engine::flow::Outputs out;
    out.on_pose = [&](const engine::flow::FrameWork& w) {
      latency.push_back(w.record.output_ns - w.record.arrival_ns);
      if (w.pose.mode == track::Mode::kTrack) track_latency.push_back(latency.back());
      tracked += w.pose.mode == track::Mode::kTrack;
      ++total;
    };
    int64_t done = 0;
    double s = 0;
    for (int pass = 0; pass < c.repeat; ++pass) {
      frames.rewind();
      if (c.runner == Runner::serial) {
        const auto st = engine::flow::run_serial(frames, *m.rig, tracker, out);
        done += st.frames;
        s += st.seconds;
      } else {
        engine::flow::GraphOptions o;
        o.tokens = c.tokens;
        const auto st = engine::flow::run_graph(frames, *m.rig, tracker, out, o);
        done += st.frames;
        s += st.seconds;
      }
    }
    state.SetIterationTime(s);
    frames_done += done;
    seconds += s;
    all_latency.insert(all_latency.end(), latency.begin(), latency.end());
  }
  std::sort(all_latency.begin(), all_latency.end());
  std::sort(track_latency.begin(), track_latency.end());
  // Nearest rank, in microseconds.
  auto pct_of = [](const std::vector<int64_t>& v, double p) {
    if (v.empty()) return 0.0;
    const size_t i =
        std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1);
    return static_cast<double>(v[i]) / 1e3;
  };
  auto pct = [&](double p) { return pct_of(all_latency, p); };
  state.counters["p99_track_us"] = pct_of(track_latency, 0.99);
  state.counters["fps"] = seconds > 0 ? static_cast<double>(frames_done) / seconds : 0;
  state.counters["p50_us"] = pct(0.50);
  state.counters["p99_us"] = pct(0.99);
  state.counters["track_share"] = total > 0 ? static_cast<double>(tracked) / static_cast<double>(total) : 0;
  state.SetItemsProcessed(frames_done);
}

std::string case_name(const Case& c) {
  return fmt::format("pipeline/{}x{}/{}/{}", c.width, c.width * 3 / 4,
                     c.recognition ? "recognition" : "tracking",
                     c.runner == Runner::serial ? "serial" : fmt::format("graph_tokens{}", c.tokens));
}

std::vector<Case> cases() {
  std::vector<Case> cs;
  for (int width : {320, 640}) {
    for (bool recognition : {false, true}) {
      // Recognition is ~100x slower per frame: fewer passes.
      const int repeat = recognition ? 1 : (width == 320 ? 10 : 4);
      cs.push_back({width, recognition, Runner::serial, 0, repeat});
      for (int tokens : {1, 2, 4}) cs.push_back({width, recognition, Runner::graph, tokens, repeat});
    }
  }
  return cs;
}

// Keeps the medians of the repetitions (or the single runs) for the results table.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Row {
    double fps = 0, p50 = 0, p99 = 0, p99_track = 0, track_share = 0;
  };
  std::map<std::string, Row> rows;
  int repetitions = 1;

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration && repetitions <= 1;
      if (!median && !single) continue;
      std::string name = r.run_name.function_name;
      Row row;
      auto get = [&](const char* k) {
        auto it = r.counters.find(k);
        return it == r.counters.end() ? 0.0 : static_cast<double>(it->second);
      };
      row.fps = get("fps");
      row.p50 = get("p50_us");
      row.p99 = get("p99_us");
      row.p99_track = get("p99_track_us");
      row.track_share = get("track_share");
      rows[name] = row;
    }
  }
};

std::string results_table(const CollectingReporter& rep, int repetitions) {
  std::string t;
  t += "## Pipeline (bench/bench_pipeline)\n\n";
  t += fmt::format("Machine: {}\n\n", profiling::describe_machine());
  t += fmt::format(
      "Replay of a simulated 200-frame sweep-x recording ({}), preloaded in memory; medians of {} "
      "repetitions. Throughput in frames per second; latency per frame from arrival (capture) to output, "
      "from the latency records, in microseconds; the graph's latency includes waiting behind the frames "
      "in flight (tokens). Recognition mode: recognition threshold 0 % (every frame runs both recognizers "
      "over every level). Thesis (320x240, 2004): 100 fps tracking, 9.2 fps recognition, 9 ms "
      "processing.\n\n",
      g_material.empty() ? "" : g_material.begin()->second.target, repetitions);
  t += "| size | mode | runner | fps | x serial | x thesis fps | p50 us | p99 us | p99 us, frames in TRACK | "
       "thesis 9 ms / p50 | share in TRACK |\n";
  t += "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Case& c : cases()) {
    const std::string name = case_name(c);
    auto it = rep.rows.find(name);
    if (it == rep.rows.end()) continue;
    Case sc = c;
    sc.runner = Runner::serial;
    sc.tokens = 0;
    auto s = rep.rows.find(case_name(sc));
    const double serial_fps = s == rep.rows.end() ? 0 : s->second.fps;
    const auto& r = it->second;
    const double thesis_fps = c.recognition ? 9.2 : 100.0;
    t += fmt::format(
        "| {}x{} | {} | {} | {:.0f} | {:.2f} | {:.1f} | {:.0f} | {:.0f} | {} | {:.1f} | {:.2f} |\n", c.width,
        c.width * 3 / 4, c.recognition ? "recognition" : "tracking",
        c.runner == Runner::serial ? "serial" : fmt::format("graph, {} tokens", c.tokens), r.fps,
        serial_fps > 0 ? r.fps / serial_fps : 0.0, r.fps / thesis_fps, r.p50, r.p99,
        r.track_share > 0 ? fmt::format("{:.0f}", r.p99_track) : std::string("-"),
        r.p50 > 0 ? 9000.0 / r.p50 : 0.0, r.track_share);
  }
  return t;
}

void write_results(const fs::path& file, const std::string& table) {
  const std::string begin = "<!-- bench-pipeline:begin -->", end = "<!-- bench-pipeline:end -->";
  std::string text;
  if (fs::exists(file)) {
    std::ifstream in(file);
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string section = begin + "\n" + table + end;
  const auto b = text.find(begin), e = text.find(end);
  if (b != std::string::npos && e != std::string::npos && e > b) {
    text.replace(b, e + end.size() - b, section);
  } else {
    if (!text.empty() && text.back() != '\n') text += '\n';
    if (!text.empty()) text += '\n';
    text += section + "\n";
  }
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out.flush()) throw std::runtime_error(tmp.string() + ": cannot write");
  }
  fs::rename(tmp, file);
}

}  // namespace

int main(int argc, char** argv) {
  std::string results;
  std::vector<char*> args;
  g_work = fs::temp_directory_path() / "headtrack-bench-pipeline";
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--work=", 0) == 0) {
      g_work = a.substr(7);
    } else {
      args.push_back(argv[i]);
    }
  }
  int n = static_cast<int>(args.size());
  for (const Case& c : cases()) {
    benchmark::RegisterBenchmark(case_name(c).c_str(), bm_pipeline, c)
        ->Iterations(1)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  CollectingReporter rep;
  int repetitions = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--benchmark_repetitions=", 0) == 0) repetitions = std::max(1, std::stoi(a.substr(24)));
  }
  rep.repetitions = repetitions;
  try {
    benchmark::RunSpecifiedBenchmarks(&rep);
    if (!results.empty()) {
      write_results(results, results_table(rep, repetitions));
      fmt::print("wrote {}\n", results);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_pipeline: {}\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
