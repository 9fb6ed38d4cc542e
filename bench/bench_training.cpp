// Google Benchmark program for training time (issue 4): `headtrack train` on the 512-frame 320x240
// training recording of the README's session (the video person on the training trajectory in front of
// Middlebury cones), against the goal of 5 s on this machine and the thesis's "under 2 minutes".
//
//   bench_training [--results=bench/RESULTS.md] [--work=DIR] [Google Benchmark flags]
//
// Set-up (not timed): the recording is simulated through stages/sim into a temporary folder (or into
// --work=DIR, reused when it is already there), copied as a PGM recording (frame_format: pgm, the same
// frames), and preloaded into memory for the phase benchmarks; the same at 640x480.
// Timed, each a whole training per iteration, medians of the repetitions (default 5):
//   train/whole/recording   what `headtrack train` does before writing: read the recording (PNG
//                           decoding), front ends and collectors, the three banks of both cameras, the
//                           confidence statistics (track::train_user)
//   train/whole/recording-pgm  the same from the PGM copy of the recording
//   train/whole/memory      the same from frames preloaded in memory (no decoding)
//   train/phase/read        decoding the 512 pairs alone (PNG); read-pgm: from the PGM copy
//   train640/...            whole/recording, whole/recording-pgm, whole/memory at 640x480
//   format/NAME             decoding the 1024 frames of the recording encoded in memory as NAME (PNG at
//                           zlib levels 0, 1 (today's), 3; PGM; TIFF uncompressed and LZW; FFV1 in
//                           Matroska, read from two files through OpenCV's FFmpeg backend), with the
//                           bytes a frame takes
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
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/flow/memory_source.hpp"
#include "io/recording.hpp"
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

constexpr double kGoalSeconds = 1.0;  // issue 19 (issue 4's was 5 s)
constexpr double kThesisSeconds = 120.0;
constexpr int kFrames = 512;

// The training material of one frame size, made once by the set-up.
struct Material {
  fs::path recording;      // PNG frames (today's format)
  fs::path recording_pgm;  // the same frames as PGM
  std::unique_ptr<engine::flow::MemorySource> frames;
  track::TrainOptions options;
  // The training sets of both cameras (for the bank phases).
  std::unique_ptr<track::CollectedTraining> sets;
};

fs::path g_work;
bool g_remove_work = false;
std::string g_skip;                                   // set when the shared data is missing
std::map<int, std::unique_ptr<Material>> g_material;  // by width: 320, 640

fs::path data_folder() {
  const char* env = std::getenv("HEADTRACK_DATA");
  return env != nullptr && *env != '\0' ? fs::path(env) : fs::path(HEADTRACK_DATA_DEFAULT);
}

// The README's training recording: `headtrack simulate --target video --trajectory training
// --background middlebury:cones` (512 frames, 320x240, seed 1).
sim::Scene training_scene(const fs::path& data, int width) {
  sim::Scene s;
  s.frames = kFrames;
  s.rig.size = cv::Size(width, width * 3 / 4);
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

// A PGM copy of `png` (frames, timestamps, calib.yml, truth.csv), unless it is there already.
void copy_as_pgm(const fs::path& png, const fs::path& pgm) {
  if (fs::exists(pgm / "meta.yml")) return;
  io::RecordingSource in(png);
  io::RecordingWriter out(pgm, in.size(), in.fps(), in.meta().source, true, io::FrameFormat::kPgm);
  cv::Mat l, r;
  io::FrameInfo info;
  while (in.read(l, r, info)) out.write(l, r, info);
  for (const char* extra : {"calib.yml", "truth.csv"}) fs::copy_file(png / extra, out.staging_dir() / extra);
  out.finish();
}

Material* material(int width = 320) {
  if (auto it = g_material.find(width); it != g_material.end()) return it->second.get();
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
  m->recording = g_work / (width == 320 ? std::string("train") : fmt::format("train{}", width));
  m->recording_pgm = m->recording.string() + "-pgm";
  if (!fs::exists(m->recording / "meta.yml")) {
    fmt::print(stderr, "bench_training: simulating {} (512 frames, not timed)\n", m->recording.string());
    sim::SimulationOptions so;
    so.out = m->recording;
    so.overwrite = true;
    sim::write_simulation(training_scene(data, width), so);
  }
  copy_as_pgm(m->recording, m->recording_pgm);
  m->options.user = "bench";
  m->options.frames = kFrames;
  m->options.left = track::parse_ellipse(sim::first_target_ellipse(m->recording));
  auto file = io::open_source(m->recording.string());
  m->frames = std::make_unique<engine::flow::MemorySource>(*file, kFrames);
  auto rig = open_rig(*m);
  m->sets = std::make_unique<track::CollectedTraining>(track::collect_training(*m->frames, *rig, m->options));
  return (g_material[width] = std::move(m)).get();
}

// The frames of the 320x240 recording encoded in memory in each format of the format table; the bytes a
// frame takes (median over the 1024 frames would hide nothing: the mean is given).
struct Encoded {
  std::vector<std::vector<unsigned char>> frames;  // left 0..511, then right 0..511
  fs::path left_video, right_video;                // FFV1 only: Matroska files
  double bytes_per_frame = 0;
};
std::map<std::string, Encoded> g_encoded;

struct Format {
  std::string name, what, extension;
  std::vector<int> params;
};

std::vector<Format> formats() {
  return {
      {"png0", "PNG, zlib level 0 (stored)", ".png", {cv::IMWRITE_PNG_COMPRESSION, 0}},
      {"png1", "PNG, zlib level 1 (today's recordings)", ".png", {cv::IMWRITE_PNG_COMPRESSION, 1}},
      {"png3", "PNG, zlib level 3 (OpenCV's default)", ".png", {cv::IMWRITE_PNG_COMPRESSION, 3}},
      {"pgm", "PGM (P5), frame_format: pgm", ".pgm", {cv::IMWRITE_PXM_BINARY, 1}},
      {"tiff", "TIFF, uncompressed", ".tiff", {cv::IMWRITE_TIFF_COMPRESSION, 1}},
      {"tiff-lzw", "TIFF, LZW", ".tiff", {cv::IMWRITE_TIFF_COMPRESSION, 5}},
      {"ffv1", "FFV1 in Matroska (.mkv, FFmpeg through OpenCV), one file a side", ".mkv", {}},
  };
}

// Encodes the recording's frames as `f` (once), checking every frame decodes back bit-exact.
const Encoded& encoded(const Format& f, Material& m) {
  if (auto it = g_encoded.find(f.name); it != g_encoded.end()) return it->second;
  Encoded e;
  std::vector<cv::Mat> frames;
  m.frames->rewind();
  cv::Mat l, r;
  io::FrameInfo info;
  std::vector<cv::Mat> left, right;
  while (m.frames->read(l, r, info)) {
    left.push_back(l.clone());
    right.push_back(r.clone());
  }
  frames = left;
  frames.insert(frames.end(), right.begin(), right.end());
  size_t bytes = 0;
  if (f.name == "ffv1") {
    e.left_video = g_work / "format-left.mkv";
    e.right_video = g_work / "format-right.mkv";
    for (const auto& [file, side] : {std::pair{e.left_video, &left}, std::pair{e.right_video, &right}}) {
      cv::VideoWriter w(file.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('F', 'F', 'V', '1'), 30,
                        side->front().size(), false);
      if (!w.isOpened()) throw std::runtime_error("cannot write FFV1 to " + file.string());
      for (const cv::Mat& frame : *side) w.write(frame);
      w.release();
      bytes += fs::file_size(file);
      cv::VideoCapture c(file.string(), cv::CAP_FFMPEG);
      cv::Mat back, gray;
      for (const cv::Mat& frame : *side) {
        if (!c.read(back)) throw std::runtime_error(file.string() + ": fewer frames back");
        cv::cvtColor(back, gray, cv::COLOR_BGR2GRAY);
        if (cv::norm(gray, frame, cv::NORM_INF) != 0) throw std::runtime_error("FFV1 is not lossless here");
      }
    }
  } else {
    for (const cv::Mat& frame : frames) {
      std::vector<unsigned char> out;
      if (!cv::imencode(f.extension, frame, out, f.params))
        throw std::runtime_error("cannot encode " + f.name);
      if (cv::norm(cv::imdecode(out, cv::IMREAD_UNCHANGED), frame, cv::NORM_INF) != 0)
        throw std::runtime_error(f.name + " is not lossless here");
      bytes += out.size();
      e.frames.push_back(std::move(out));
    }
  }
  e.bytes_per_frame = static_cast<double>(bytes) / static_cast<double>(frames.size());
  return g_encoded[f.name] = std::move(e);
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
  int width = 320;  // the material's frame width
};

std::vector<Case> cases() {
  std::vector<Case> cs;
  // From the recording as simulated (PNG) and from its PGM copy.
  const auto recording_of = [](bool pgm) { return pgm ? &Material::recording_pgm : &Material::recording; };
  for (const bool pgm : {false, true}) {
    cs.push_back(
        {pgm ? "train/whole/recording-pgm" : "train/whole/recording",
         pgm ? "the same from the PGM copy of the recording (frame_format: pgm)"
             : "`headtrack train` before writing: read + decode, front ends, collectors, banks, statistics",
         true, [dir = recording_of(pgm)](benchmark::State& st, Material& m) {
           const std::string rec = (m.*dir).string();
           time_each(st, [&] {
             auto source = io::open_source(rec);
             track::Rig rig = track::open_rig(rec, source->size(), std::nullopt, std::nullopt);
             benchmark::DoNotOptimize(track::train_user(*source, rig, m.options));
           });
         }});
  }
  cs.push_back({"train/whole/memory", "the same, frames preloaded in memory", true,
                [](benchmark::State& st, Material& m) {
                  auto rig = open_rig(m);
                  time_each(st, [&] {
                    m.frames->rewind();
                    benchmark::DoNotOptimize(track::train_user(*m.frames, *rig, m.options));
                  });
                }});
  for (const bool pgm : {false, true}) {
    cs.push_back({pgm ? "train/phase/read-pgm" : "train/phase/read",
                  pgm ? "phase: reading and decoding the 512 PGM pairs"
                      : "phase: reading and decoding the 512 PNG pairs",
                  false, [dir = recording_of(pgm)](benchmark::State& st, Material& m) {
                    time_each(st, [&] {
                      auto source = io::open_source((m.*dir).string());
                      engine::flow::MemorySource frames(*source, kFrames);
                      benchmark::DoNotOptimize(frames.loaded());
                    });
                  }});
  }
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
  // 640x480: the three whole trainings (the cases above with the 640 material).
  for (size_t i = 0; i < 3; ++i) {
    Case c = cs[i];
    c.name = "train640" + c.name.substr(5);
    c.width = 640;
    cs.push_back(std::move(c));
  }
  for (const Format& f : formats()) {
    cs.push_back({"format/" + f.name, f.what, false, [f](benchmark::State& st, Material& m) {
                    const Encoded& e = encoded(f, m);
                    cv::Mat out, gray;
                    time_each(st, [&] {
                      if (f.name == "ffv1") {
                        for (const fs::path& file : {e.left_video, e.right_video}) {
                          cv::VideoCapture c(file.string(), cv::CAP_FFMPEG);
                          while (c.read(out)) cv::cvtColor(out, gray, cv::COLOR_BGR2GRAY);
                        }
                      } else {
                        for (const auto& bytes : e.frames) out = cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
                      }
                      benchmark::DoNotOptimize(out.data);
                    });
                  }});
  }
  return cs;
}

void run_case(benchmark::State& state, const Case& c) {
  Material* m = material(c.width);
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
  auto wall = [&](const std::string& name) {
    auto it = rep.seconds.find(name);
    return it == rep.seconds.end() ? 0.0 : it->second.wall;
  };
  std::string t;
  t += "## Training time (bench/bench_training)\n\n";
  t += fmt::format("Machine: {}. Load average (1, 5, 15 min) before the run: {}; after: {}.\n\n",
                   profiling::describe_machine(), load_before, load_average());
  t += fmt::format(
      "The README's training recording (simulated: the franck.mp4 video person on the training trajectory "
      "in front of Middlebury cones, {} frames, 320x240, and the same scene at 640x480), trained as "
      "`headtrack train` does, from the recording as simulated (PNG frames) and from its copy as PGM "
      "frames (`--frame-format pgm`); wall-clock medians of {} repetitions (CPU ms: the benchmark thread's "
      "CPU time, median). Goal (issue 19): at most {:.0f} s at 320x240; thesis: under {:.0f} s (2 "
      "minutes). PNG / this: the PNG recording's median over this one's, same size.\n\n",
      kFrames, repetitions, kGoalSeconds, kThesisSeconds);
  t += "| benchmark | what | median ms | CPU ms | goal 1 s / median | thesis 120 s / median | PNG / this |\n";
  t += "|---|---|---:|---:|---:|---:|---:|\n";
  for (const Case& c : cases()) {
    if (c.name.rfind("format/", 0) == 0) continue;
    auto it = rep.seconds.find(c.name);
    if (it == rep.seconds.end()) continue;
    const double s = it->second.wall;
    const std::string ratios =
        c.whole ? fmt::format("{:.2f} | {:.0f}", kGoalSeconds / s, kThesisSeconds / s) : std::string("- | -");
    const std::string prefix = c.name.substr(0, c.name.find('/'));
    const double png = wall(c.whole ? prefix + "/whole/recording" : "train/phase/read");
    const bool against_png =
        c.name.find("-pgm") != std::string::npos || c.name.find("/memory") != std::string::npos;
    const std::string vs = against_png && png > 0 ? fmt::format("{:.1f}", png / s) : std::string("-");
    t += fmt::format("| {} | {} | {:.1f} | {:.1f} | {} | {} |\n", c.name, c.what, 1e3 * s,
                     1e3 * it->second.cpu, ratios, vs);
  }
  const double png1 = wall("format/png1");
  if (png1 > 0) {
    t += fmt::format(
        "\nLossless formats (OpenCV 4.6): the 1024 frames of the 320x240 recording encoded in memory (FFV1: "
        "two .mkv files, one a side, in the page cache), decoded in one thread; every frame checked to "
        "decode back bit-exact in the set-up. Medians of {} repetitions.\n\n",
        repetitions);
    t += "| benchmark | format | decode us / frame | kB / frame | png1 time / this | bytes / png1 |\n";
    t += "|---|---|---:|---:|---:|---:|\n";
    const double png1_bytes = g_encoded.count("png1") ? g_encoded["png1"].bytes_per_frame : 0;
    for (const Format& f : formats()) {
      const double s = wall("format/" + f.name);
      if (s <= 0 || !g_encoded.count(f.name)) continue;
      const double bytes = g_encoded[f.name].bytes_per_frame;
      t += fmt::format("| format/{} | {} | {:.1f} | {:.1f} | {:.1f} | {:.2f} |\n", f.name, f.what,
                       1e6 * s / (2.0 * kFrames), bytes / 1e3, png1 / s,
                       png1_bytes > 0 ? bytes / png1_bytes : 0.0);
    }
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
  g_encoded.clear();
  g_material.clear();
  if (g_remove_work) {
    std::error_code ignored;
    fs::remove_all(g_work, ignored);
  }
  benchmark::Shutdown();
  return rc;
}
