// Google Benchmark program for training time (issue 4): `headtrack train` on the 512-frame 320x240
// training recording of the README's session (the video person on the training trajectory in front of
// Middlebury cones), against the goal of 5 s on this machine and the thesis's "under 2 minutes".
//
//   bench_training [--results=bench/RESULTS.md] [--work=DIR] [Google Benchmark flags]
//
// Set-up (not timed): the recording is simulated through stages/sim into a temporary folder (or into
// --work=DIR, reused when it is already there), and preloaded into memory for the phase benchmarks.
// Timed, each a whole training per iteration, medians of the repetitions (default 5):
//   train/whole/recording   what `headtrack train` does before writing: read the recording (PNG
//                           decoding), front ends and collectors, the three banks of both cameras, the
//                           confidence statistics (track::train_user)
//   train/whole/memory      the same from frames preloaded in memory (no decoding)
//   train/phase/read        decoding the 512 pairs alone
//   train/phase/collection  front ends + training collectors of both cameras (frames in memory)
//   train/phase/recognizer  pairwise averaging, both cameras
//   train/phase/detector    SOM of 64, both cameras
//   train/phase/tracker     SOM of 8, both cameras
//   train/write_profile     writing the profile folder (PNG bank images, profile.yml)
// --results writes the table of medians into the file between <!-- bench-training:begin --> and
// <!-- bench-training:end --> (the rest of the file is kept).
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/flow/memory_source.hpp"
#include "net/training.hpp"
#include "profiling/machine.hpp"
#include "results_section.hpp"
#include "sim/scene.hpp"
#include "sim/simulation.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

constexpr double kGoalSeconds = 5.0;
constexpr double kThesisSeconds = 120.0;
constexpr int kFrames = 512;

// The training material, made once by the set-up.
struct Material {
  fs::path recording;
  std::unique_ptr<engine::flow::MemorySource> frames;
  track::TrainOptions options;
  // The training sets of both cameras (for the bank phases).
  std::unique_ptr<track::CollectedTraining> sets;
};

fs::path g_work;
bool g_remove_work = false;
std::string g_skip;  // set when the shared data is missing
std::unique_ptr<Material> g_material;

fs::path data_folder() {
  const char* env = std::getenv("HEADTRACK_DATA");
  return env != nullptr && *env != '\0' ? fs::path(env) : fs::path(HEADTRACK_DATA_DEFAULT);
}

// The README's training recording: `headtrack simulate --target video --trajectory training
// --background middlebury:cones` (512 frames, 320x240, seed 1).
sim::Scene training_scene(const fs::path& data) {
  sim::Scene s;
  s.frames = kFrames;
  s.background = sim::middlebury_background("cones", data);
  sim::PersonConfig p = sim::video_person(data, 0);
  p.name = "target";
  p.trajectory.kind = sim::TrajectoryConfig::Kind::Training;
  s.people.push_back(std::move(p));
  sim::validate(s, "bench_training");
  return s;
}

std::unique_ptr<track::Rig> open_rig(const Material& m) {
  return std::make_unique<track::Rig>(
      track::open_rig(m.recording.string(), m.frames->size(), std::nullopt, std::nullopt));
}

Material* material() {
  if (g_material) return g_material.get();
  if (!g_skip.empty()) return nullptr;
  const fs::path data = data_folder();
  if (!fs::exists(data / "SOURCES.md") || !fs::exists(data / "faces" / "video" / "franck.mp4")) {
    g_skip = fmt::format(
        "the shared data folder ({}) is missing or lacks faces/video/franck.mp4: set HEADTRACK_DATA",
        data.string());
    return nullptr;
  }
  auto m = std::make_unique<Material>();
  fs::create_directories(g_work);
  m->recording = g_work / "train";
  if (!fs::exists(m->recording / "meta.yml")) {
    fmt::print(stderr, "bench_training: simulating {} (512 frames, not timed)\n", m->recording.string());
    sim::SimulationOptions so;
    so.out = m->recording;
    so.overwrite = true;
    sim::write_simulation(training_scene(data), so);
  }
  m->options.user = "bench";
  m->options.frames = kFrames;
  m->options.left = track::parse_ellipse(sim::first_target_ellipse(m->recording));
  auto file = io::open_source(m->recording.string());
  m->frames = std::make_unique<engine::flow::MemorySource>(*file, kFrames);
  auto rig = open_rig(*m);
  m->sets = std::make_unique<track::CollectedTraining>(track::collect_training(*m->frames, *rig, m->options));
  g_material = std::move(m);
  return g_material.get();
}

// Times one call of `work` per iteration (wall clock, manual time).
void time_each(benchmark::State& state, const std::function<void()>& work) {
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    work();
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
}

struct Case {
  std::string name;
  std::string what;  // for the table
  // Whether the time counts towards the goal ("headtrack train" before the file writing).
  bool whole = false;
  std::function<void(benchmark::State&, Material&)> run;
};

std::vector<Case> cases() {
  std::vector<Case> cs;
  cs.push_back({"train/whole/recording",
                "`headtrack train` before writing: read + decode, front ends, collectors, banks, statistics",
                true, [](benchmark::State& st, Material& m) {
                  time_each(st, [&] {
                    auto source = io::open_source(m.recording.string());
                    track::Rig rig =
                        track::open_rig(m.recording.string(), source->size(), std::nullopt, std::nullopt);
                    benchmark::DoNotOptimize(track::train_user(*source, rig, m.options));
                  });
                }});
  cs.push_back({"train/whole/memory", "the same, frames preloaded in memory", true,
                [](benchmark::State& st, Material& m) {
                  auto rig = open_rig(m);
                  time_each(st, [&] {
                    m.frames->rewind();
                    benchmark::DoNotOptimize(track::train_user(*m.frames, *rig, m.options));
                  });
                }});
  cs.push_back({"train/phase/read", "phase: reading and decoding the 512 PNG pairs", false,
                [](benchmark::State& st, Material& m) {
                  time_each(st, [&] {
                    auto source = io::open_source(m.recording.string());
                    engine::flow::MemorySource frames(*source, kFrames);
                    benchmark::DoNotOptimize(frames.loaded());
                  });
                }});
  cs.push_back({"train/phase/collection",
                "phase: front ends + training collectors (training net + head tracker), both cameras", false,
                [](benchmark::State& st, Material& m) {
                  auto rig = open_rig(m);
                  time_each(st, [&] {
                    m.frames->rewind();
                    const track::CollectedTraining c = track::collect_training(*m.frames, *rig, m.options);
                    benchmark::DoNotOptimize(c.frames);
                  });
                }});
  cs.push_back({"train/phase/recognizer", "phase: recognizer (256, pairwise averages), both cameras", false,
                [](benchmark::State& st, Material& m) {
                  time_each(st, [&] {
                    for (const auto* c : {&*m.sets->left, &*m.sets->right})
                      benchmark::DoNotOptimize(net::train_recognizer(c->training_set()));
                  });
                }});
  cs.push_back({"train/phase/detector", "phase: detector SOM (64), both cameras", false,
                [](benchmark::State& st, Material& m) {
                  time_each(st, [&] {
                    uint64_t seed = m.options.seed;
                    for (const auto* c : {&*m.sets->left, &*m.sets->right}) {
                      benchmark::DoNotOptimize(
                          net::train_som(c->training_set(), track::kDetectorVectors, net::SomParams{}, seed));
                      seed += 2;
                    }
                  });
                }});
  cs.push_back({"train/phase/tracker", "phase: tracker SOM (8), both cameras", false,
                [](benchmark::State& st, Material& m) {
                  time_each(st, [&] {
                    uint64_t seed = m.options.seed + 1;
                    for (const auto* c : {&*m.sets->left, &*m.sets->right}) {
                      benchmark::DoNotOptimize(
                          net::train_som(c->training_set(), track::kTrackerVectors, net::SomParams{}, seed));
                      seed += 2;
                    }
                  });
                }});
  cs.push_back({"train/write_profile", "writing the profile (bank PNGs, profile.yml; not in the goal)", false,
                [](benchmark::State& st, Material& m) {
                  auto rig = open_rig(m);
                  m.frames->rewind();
                  const track::Profile p = track::train_user(*m.frames, *rig, m.options);
                  const fs::path profiles = g_work / "profiles";
                  time_each(st, [&] { track::save_profile(profiles, p); });
                }});
  return cs;
}

void run_case(benchmark::State& state, const Case& c) {
  Material* m = material();
  if (m == nullptr) {
    state.SkipWithError(g_skip.c_str());
    return;
  }
  c.run(state, *m);
}

// Keeps the median (or the single run) of each benchmark, in seconds: wall clock (what the goal is
// about) and the benchmark thread's CPU time (what a loaded machine inflates least).
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  struct Times {
    double wall = 0, cpu = 0;
  };
  std::map<std::string, Times> seconds;
  int repetitions = 1;

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration && repetitions <= 1;
      if (!median && !single) continue;
      // Manual time, reported per iteration in the benchmark's unit (ms).
      seconds[r.run_name.function_name] = {r.GetAdjustedRealTime() / 1e3, r.GetAdjustedCPUTime() / 1e3};
    }
  }
};

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  return fmt::format("{:.2f}, {:.2f}, {:.2f}", a, b, c);
}

std::string results_table(const CollectingReporter& rep, int repetitions, const std::string& load_before) {
  std::string t;
  t += "## Training time (bench/bench_training)\n\n";
  t += fmt::format("Machine: {}. Load average (1, 5, 15 min) before the run: {}; after: {}.\n\n",
                   profiling::describe_machine(), load_before, load_average());
  t += fmt::format(
      "The README's training recording (simulated: the franck.mp4 video person on the training trajectory "
      "in front of Middlebury cones, {} frames, 320x240), trained as `headtrack train` does; wall-clock "
      "medians of {} repetitions (CPU ms: the benchmark thread's CPU time, median). Goal: at most {:.0f} s; "
      "thesis: under {:.0f} s (2 minutes).\n\n",
      kFrames, repetitions, kGoalSeconds, kThesisSeconds);
  t += "| benchmark | what | median ms | CPU ms | goal 5 s / median | thesis 120 s / median |\n";
  t += "|---|---|---:|---:|---:|---:|\n";
  for (const Case& c : cases()) {
    auto it = rep.seconds.find(c.name);
    if (it == rep.seconds.end()) continue;
    const double s = it->second.wall;
    const std::string ratios =
        c.whole ? fmt::format("{:.2f} | {:.0f}", kGoalSeconds / s, kThesisSeconds / s) : std::string("- | -");
    t += fmt::format("| {} | {} | {:.1f} | {:.1f} | {} |\n", c.name, c.what, 1e3 * s, 1e3 * it->second.cpu,
                     ratios);
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string results;
  std::vector<char*> args;
  int repetitions = 5;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--work=", 0) == 0) {
      g_work = a.substr(7);
    } else {
      if (a.rfind("--benchmark_repetitions=", 0) == 0) repetitions = std::max(1, std::stoi(a.substr(24)));
      args.push_back(argv[i]);
    }
  }
  if (g_work.empty()) {
    g_work = fs::temp_directory_path() /
             fmt::format("headtrack-bench-training-{}", static_cast<long long>(::getpid()));
    g_remove_work = true;
  }
  const std::string load_before = load_average();
  const std::vector<Case> cs = cases();
  for (const Case& c : cs) {
    benchmark::RegisterBenchmark(c.name.c_str(), [&c](benchmark::State& st) { run_case(st, c); })
        ->Iterations(1)
        ->Repetitions(repetitions)
        ->ReportAggregatesOnly(repetitions > 1)
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  CollectingReporter rep;
  rep.repetitions = repetitions;
  int rc = 0;
  try {
    benchmark::RunSpecifiedBenchmarks(&rep);
    if (!g_skip.empty()) {
      fmt::print(stderr, "bench_training: skipped: {}\n", g_skip);
    } else {
      const std::string table = results_table(rep, repetitions, load_before);
      fmt::print("\n{}", table);
      if (!results.empty()) {
        bench::write_results_section(results, "bench-training", table);
        fmt::print("wrote {}\n", results);
      }
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_training: {}\n", e.what());
    rc = 1;
  }
  g_material.reset();
  if (g_remove_work) {
    std::error_code ignored;
    fs::remove_all(g_work, ignored);
  }
  benchmark::Shutdown();
  return rc;
}
