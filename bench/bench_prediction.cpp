// Prediction of the head's 3D position (issue 17 item 3): the tracker's poses on simulated recordings,
// each motion model's position predicted T = 10, 20, 40 ms ahead, against the simulator's exact
// truth at that time (sim::Trajectory::at, not truth.csv's frames).
//
//   bench_prediction [--results=bench/RESULTS.md] [--work=DIR]
//
// Two splits. TUNE (the defaults of PredictorConfig were chosen on it): at 30 fps over Middlebury
// cones, the franck.mp4 person on sweep-x, and the dummy head (a still ORL face) on sweep-x, sweep-z
// (8 s periods) and ruler-x (at rest: the video person moves inside the video itself). Without the
// shared data a blob face stands in for both. REPORT
// (never tuned on): ORL subject 7 trained and tracked over Middlebury cones, at 60 fps, a fast sweep
// in y and z (3 s period), a diagonal sweep and a ruler in x, y and z; and the franck.mp4 person at
// 30 fps in front of teddy on a 4 s diagonal sweep with sensor noise 2.
//
// Measures, over frames the tracker located correctly with a 3D position (|smoothed - truth| < 60 mm)
// after the first 10 such frames of each run:
//  moving error (not on rulers, which move in steps no model can foresee): mean and p95 of |predicted -
//  truth(t + T)| over frames where the truth moves (speed
//    over 20 mm/s), after removing the run's constant offset between the tracker's head point and the
//    truth's face centre (the median of smoothed - truth(t) over all its measured frames, per axis);
//  rest jitter (5.3.7): per static segment (ruler marks, 10 settling frames skipped), max over its
//    frames of |predicted - mean(predicted)| per axis, worst over segments; "added" is that minus the
//    same for no prediction.
// Accuracy, not time: one pass (the tracker is deterministic), not repetitions.
// BENCH_PREDICTION_DUMP=RUN prints that run's frames (raw, smoothed, the velocity model at 20 ms, the
// truth) to stderr.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/flow/memory_source.hpp"
#include "engine/flow/session.hpp"
#include "io/frame_source.hpp"
#include "prediction/pose_predictor.hpp"
#include "profiling/machine.hpp"
#include "results_section.hpp"
#include "sim/blob_face.hpp"
#include "sim/rig.hpp"
#include "sim/scene_flags.hpp"
#include "sim/simulation.hpp"
#include "sim/trajectory.hpp"
#include "sim_material.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;
using prediction::MotionModel;

struct Sample {
  double t = 0;
  std::optional<cv::Point3d> raw, smoothed;
  cv::Vec3d truth_now;
  bool measured = false;  // located correctly with a 3D position
};

struct Run {
  std::string name, split;
  double fps = 30;
  std::vector<Sample> samples;
  sim::Scene scene;
};

fs::path g_work, g_data;
bool g_shared = false;

sim::Scene scene_for(const std::string& target, const std::string& trajectory, const std::string& background,
                     double fps, int frames, uint64_t seed, double noise) {
  sim::SceneFlags f;
  f.target = target;
  f.trajectory = trajectory;
  f.frames = frames;
  f.seed = seed;
  f.fps = fps;
  f.noise = noise;
  f.background = background;
  return sim::build_scene(f, g_data);
}

// A trained profile for `target` (a --target spelling) at `fps` over `background`, cached.
fs::path trained(const std::string& key, const std::string& target, const std::string& background,
                 double fps) {
  const fs::path dir = g_work / ("train_" + key);
  headtrack::bench::ensure_recording(dir, scene_for(target, "training", background, fps, 512, 11, 1),
                                     "bench_prediction");
  if (!fs::exists(dir / "profiles" / "user")) {
    auto source = io::open_source(dir.string());
    track::Rig rig = track::open_rig(dir.string(), source->size(), std::nullopt, std::nullopt);
    track::TrainOptions to;
    to.user = "user";
    to.frames = 512;
    to.left = track::parse_ellipse(sim::first_target_ellipse(dir));
    track::save_profile(dir / "profiles", track::train_user(*source, rig, to));
  }
  return dir / "profiles";
}

Run track_scene(const std::string& name, const std::string& split, const sim::Scene& scene,
                const fs::path& profiles) {
  const fs::path dir = g_work / name;
  headtrack::bench::ensure_recording(dir, scene, "bench_prediction");
  Run run;
  run.name = name;
  run.split = split;
  run.fps = scene.rig.fps;
  run.scene = scene;
  auto file = io::open_source(dir.string());
  engine::flow::MemorySource frames(*file);
  track::Rig rig = track::open_rig(dir.string(), file->size(), std::nullopt, std::nullopt);
  const track::Profile profile = track::load_profile(profiles, "user", rig.id);
  engine::flow::SessionDescription d;
  d.serial = true;
  engine::flow::Session session(frames, rig, profile, std::nullopt, d);
  const sim::Rig srig(scene.rig);
  const sim::Trajectory truth(scene.people.front().trajectory, srig, scene.frames);
  session.run([&](const engine::flow::FrameWork& w) {
    Sample s;
    s.t = static_cast<double>(w.info.left_timestamp_ns) * 1e-9;
    s.truth_now = truth.at(static_cast<double>(w.info.frame_id) / scene.rig.fps);
    if (w.pose.valid) {
      s.raw = w.pose.raw_mm;
      s.smoothed = w.pose.smoothed_mm;
      const cv::Point3d d3 = w.pose.smoothed_mm - cv::Point3d(s.truth_now);
      s.measured = w.pose.located && std::sqrt(d3.dot(d3)) < 60;
    }
    run.samples.push_back(s);
  });
  // The recording's timestamps start where its meta says; the truth runs from frame 0 at t = 0.
  if (!run.samples.empty()) {
    const double t0 = run.samples.front().t;
    for (Sample& s : run.samples) s.t -= t0;
  }
  return run;
}

struct Figures {
  double mean = 0, p95 = 0;  // moving error, mm
  double floor = 0;          // the same frames' raw position against the truth now (no lag, no model)
  int moving = 0;
  cv::Vec3d jitter{0, 0, 0};  // worst rest jitter per axis, mm
  int rest_segments = 0;
};

double p95(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(std::ceil(0.95 * static_cast<double>(v.size()))) - 1];
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

Figures evaluate(const Run& run, const prediction::PredictorConfig& config) {
  const sim::Rig srig(run.scene.rig);
  const sim::Trajectory truth(run.scene.people.front().trajectory, srig, run.scene.frames);
  // The run's constant offset between the tracker's head point and the truth's face centre.
  cv::Vec3d offset;
  for (int k = 0; k < 3; ++k) {
    std::vector<double> d;
    for (const Sample& s : run.samples)
      if (s.measured) d.push_back(cv::Vec3d(*s.smoothed)[k] - s.truth_now[k]);
    offset[k] = median(d);
  }
  prediction::PosePredictor p(config);
  // A ruler moves in steps between marks: no model can foresee a step, so it is measured at rest only.
  const bool steps = run.scene.people.front().trajectory.kind == sim::TrajectoryConfig::Kind::Ruler;
  Figures f;
  std::vector<double> errors;
  double floor_sum = 0;
  int measured = 0;
  // Rest segments: runs of frames whose truth does not move.
  std::vector<cv::Vec3d> segment;
  auto close_segment = [&] {
    if (segment.size() >= 5) {
      cv::Vec3d mean(0, 0, 0);
      for (const auto& q : segment) mean += q;
      mean /= static_cast<double>(segment.size());
      for (const auto& q : segment)
        for (int k = 0; k < 3; ++k) f.jitter[k] = std::max(f.jitter[k], std::abs(q[k] - mean[k]));
      ++f.rest_segments;
    }
    segment.clear();
  };
  int still = 0;
  for (size_t i = 0; i < run.samples.size(); ++i) {
    const Sample& s = run.samples[i];
    const auto out = p.push(s.t, s.raw, s.smoothed);
    if (const char* dump = std::getenv("BENCH_PREDICTION_DUMP"); dump != nullptr && run.name == dump &&
                                                                 config.model == MotionModel::kVelocity &&
                                                                 config.ahead_s == 0.02) {
      fmt::print(
          stderr, "{} {:.4f} raw {} sm {} out {} truth {}\n", i, s.t,
          s.raw ? fmt::format("{:.2f},{:.2f},{:.2f}", s.raw->x, s.raw->y, s.raw->z) : "-",
          s.smoothed ? fmt::format("{:.2f},{:.2f},{:.2f}", s.smoothed->x, s.smoothed->y, s.smoothed->z) : "-",
          out ? fmt::format("{:.2f},{:.2f},{:.2f}", out->x, out->y, out->z) : "-",
          fmt::format("{:.1f},{:.1f},{:.1f}", s.truth_now[0], s.truth_now[1], s.truth_now[2]));
    }
    const double frame_t = static_cast<double>(i) / run.fps;
    const cv::Vec3d ahead = truth.at(frame_t + config.ahead_s);
    const cv::Vec3d prev = truth.at(frame_t - 0.5 / run.fps), next = truth.at(frame_t + 0.5 / run.fps);
    const double speed = cv::norm(next - prev) * run.fps;
    const bool at_rest = cv::norm(next - prev) < 1e-6 && cv::norm(ahead - s.truth_now) < 1e-6;
    still = at_rest ? still + 1 : 0;
    if (!at_rest) close_segment();
    if (!s.measured || !out) {
      if (!at_rest) continue;
      close_segment();
      continue;
    }
    if (++measured <= 10) continue;
    const cv::Vec3d q = cv::Vec3d(*out) - offset;
    if (speed > 20 && !steps) {
      errors.push_back(cv::norm(q - ahead));
      floor_sum += cv::norm(cv::Vec3d(*s.raw) - offset - s.truth_now);
    }
    if (at_rest && still > 10) segment.push_back(q);
  }
  close_segment();
  f.moving = static_cast<int>(errors.size());
  if (!errors.empty()) {
    double sum = 0;
    for (double e : errors) sum += e;
    f.mean = sum / static_cast<double>(errors.size());
    f.floor = floor_sum / static_cast<double>(errors.size());
    f.p95 = p95(errors);
  }
  return f;
}

void set_sweep(sim::Scene& s, cv::Vec3d from, cv::Vec3d to, double period) {
  sim::TrajectoryConfig& t = s.people.front().trajectory;
  t.kind = sim::TrajectoryConfig::Kind::Sweep;
  t.from = from;
  t.to = to;
  t.period_s = period;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path results;
  g_work = fs::temp_directory_path() / "headtrack-bench-prediction";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--work=", 0) == 0) {
      g_work = a.substr(7);
    } else {
      fmt::print(
          stderr,
          "bench_prediction: unknown argument {}\nusage: bench_prediction [--results=FILE] [--work=DIR]\n",
          a);
      return 2;
    }
  }
  try {
    fs::create_directories(g_work);
    g_data = headtrack::bench::data_folder(HEADTRACK_DATA_DEFAULT);
    g_shared = fs::exists(g_data / "SOURCES.md");
    std::string rest_target = "dummy", tune_target = "video", tune_bg = "middlebury:cones",
                report_target = "orl:7", report_bg = "middlebury:teddy";
    if (!g_shared) {
      g_data.clear();
      rest_target = tune_target = report_target =
          "image:" + sim::write_blob_face(g_work).string() + "@0,0,100,120";
      tune_bg = report_bg = "uniform:60";
    }
    const cv::Vec3d sweet = sim::sweet_spot(sim::RigConfig{});
    std::vector<Run> runs;
    {
      const fs::path prof = trained("tune", tune_target, tune_bg, 30);
      runs.push_back(track_scene("tune_sweep_x_video", "tune",
                                 scene_for(tune_target, "sweep-x", tune_bg, 30, 300, 21, 1), prof));
    }
    {
      // At rest: a still face (the dummy head), since the video person moves inside the video itself.
      const fs::path prof = trained("tune_dummy", rest_target, tune_bg, 30);
      runs.push_back(track_scene("tune_sweep_x_dummy", "tune",
                                 scene_for(rest_target, "sweep-x", tune_bg, 30, 300, 24, 1), prof));
      runs.push_back(track_scene("tune_sweep_z_dummy", "tune",
                                 scene_for(rest_target, "sweep-z", tune_bg, 30, 300, 25, 1), prof));
      runs.push_back(track_scene("tune_ruler_x_dummy", "tune",
                                 scene_for(rest_target, "ruler-x", tune_bg, 30, 270, 23, 1), prof));
    }
    {
      const fs::path prof = trained("report60", report_target, report_bg, 60);
      sim::Scene fast_y = scene_for(report_target, "static", report_bg, 60, 360, 31, 1);
      set_sweep(fast_y, sweet + cv::Vec3d(0, -90, 0), sweet + cv::Vec3d(0, 90, 0), 3);
      runs.push_back(track_scene("report_fast_y_60fps", "report", fast_y, prof));
      sim::Scene fast_z = scene_for(report_target, "static", report_bg, 60, 360, 32, 1);
      set_sweep(fast_z, sweet + cv::Vec3d(0, 0, -250), sweet + cv::Vec3d(0, 0, 250), 3);
      runs.push_back(track_scene("report_fast_z_60fps", "report", fast_z, prof));
      sim::Scene diag = scene_for(report_target, "static", report_bg, 60, 360, 33, 1);
      set_sweep(diag, sweet + cv::Vec3d(-250, -60, -150), sweet + cv::Vec3d(250, 60, 200), 4);
      runs.push_back(track_scene("report_diagonal_60fps", "report", diag, prof));
      runs.push_back(track_scene("report_ruler_xyz_60fps", "report",
                                 scene_for(report_target, "ruler-xyz", report_bg, 60, 540, 34, 1), prof));
    }
    {
      const fs::path prof = trained("report30", tune_target, report_bg, 30);
      sim::Scene diag = scene_for(tune_target, "static", report_bg, 30, 240, 41, 2);
      set_sweep(diag, sweet + cv::Vec3d(200, 50, 150), sweet + cv::Vec3d(-200, -50, -100), 4);
      runs.push_back(track_scene("report_diagonal_noise2", "report", diag, prof));
    }

    const std::vector<MotionModel> models = {MotionModel::kNone, MotionModel::kLinear, MotionModel::kVelocity,
                                             MotionModel::kAcceleration};
    std::string body = fmt::format(
        "## Prediction of the head's position (bench/bench_prediction, issue 17)\n\n"
        "Machine: {}. Load average before the run: {}. Material: {}.\n\n"
        "Each run: the tracker's poses on one simulated recording; every model's position predicted T ms "
        "ahead against the simulator's exact truth at t + T. Moving error: mean / p95 of |predicted - "
        "truth(t + T)| (mm) where the truth moves over 20 mm/s, after the run's constant head-point offset. "
        "Tracker's own error: the same frames' raw position against the truth at t (no lag, no model): "
        "the part of the error no prediction removes (on the video person it includes the head's own "
        "motion inside the video, which the trajectory's truth does not know). "
        "Rest jitter (5.3.7): worst over static segments of max |predicted - segment mean| per axis (mm), "
        "x / y / z. Ratio: the model's mean moving error over no prediction's at the same T (goal at 20 "
        "ms: at most 0.5 on sweeps; added rest jitter at most 0.5 mm). Tune split: the defaults were "
        "chosen there; report split: never tuned on.\n\n",
        profiling::describe_machine(), headtrack::bench::load_average(),
        g_shared ? "franck.mp4 and ORL subject 7 from ../shared/data"
                 : "a synthetic blob face (no shared data)");
    for (double ahead_ms : {10.0, 20.0, 40.0}) {
      body += fmt::format(
          "T = {:.0f} ms\n\n| split | run | frames | model | moving mm mean | p95 | ratio | tracker's own "
          "error | rest jitter x / y / z | added (max axis) "
          "|\n|---|---|---:|---|---:|---:|---:|---:|---|---:|\n",
          ahead_ms);
      for (const Run& run : runs) {
        Figures none;
        for (MotionModel m : models) {
          prediction::PredictorConfig c;
          c.model = m;
          c.ahead_s = ahead_ms / 1000;
          const Figures f = evaluate(run, c);
          if (m == MotionModel::kNone) none = f;
          const double added = std::max(
              {f.jitter[0] - none.jitter[0], f.jitter[1] - none.jitter[1], f.jitter[2] - none.jitter[2]});
          body += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", run.split, run.name,
                              run.samples.size(), prediction::to_string(m),
                              f.moving > 0 ? fmt::format("{:.2f}", f.mean) : "-",
                              f.moving > 0 ? fmt::format("{:.2f}", f.p95) : "-",
                              f.moving > 0 && none.mean > 0 ? fmt::format("{:.2f}", f.mean / none.mean) : "-",
                              f.moving > 0 ? fmt::format("{:.2f}", f.floor) : "-",
                              f.rest_segments > 0 ? fmt::format("{:.2f} / {:.2f} / {:.2f}", f.jitter[0],
                                                                f.jitter[1], f.jitter[2])
                                                  : "-",
                              f.rest_segments > 0 ? fmt::format("{:+.2f}", added) : "-");
        }
      }
      body += "\n";
    }
    fmt::print("{}", body);
    if (!results.empty()) headtrack::bench::write_results_section(results, "bench-prediction", body);
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_prediction: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
