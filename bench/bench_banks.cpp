// Several recognizer banks per side (issue 17 item 4, thesis 7.2; `train --banks K`): the gain in lock
// rate and first-lock time on the hard scenes (sim/hard_scenes.hpp) against one bank per side, and the
// cost in recognition time.
//
//   bench_banks [--split=report|tune] [--people=N] [--frames=N] [--sets=orl,video] [--skip-protocol]
//               [--results=bench/RESULTS.md] [Google Benchmark flags, e.g. --benchmark_repetitions=5]
// --sets keeps the people of those face sets (default all); --people N an even spread of N of them (0:
// all).
//
// 1. The recognizer-only protocol (trials/recognition_protocol.hpp: per person a profile from that
//    person's 512-frame training, then `--frames` test frames, each recognized afresh over both cameras
//    and three levels with the background test, 3-5 others of the split in view) with K = 1, 2, 3 banks
//    per side, parted by time and by appearance (track/training.hpp split_training), the same people,
//    scenes and seeds for every K. Lock rate = frames locked on the user / frames; first lock = the first
//    test frame locked on the user (0 = at once); wrong locks = frames locked off the user.
// 2. Google Benchmark: one recognition frame (Tracker::reset, then process: both cameras, three levels,
//    every bank) on one thread, 20 scenes of the split at 320x240, K = 1, 2, 3 (time split); ratios
//    against K = 1 in the same run, medians of the repetitions.
// --results writes the tables between <!-- bench-banks:begin --> and <!-- bench-banks:end -->.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <memory>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "calib/stereo_calibration.hpp"
#include "profiling/machine.hpp"
#include "results_section.hpp"
#include "sim/face_sets.hpp"
#include "sim/hard_scenes.hpp"
#include "sim/rig.hpp"
#include "sim_material.hpp"
#include "track/front_end.hpp"
#include "track/tracker.hpp"
#include "track/training.hpp"
#include "trials/recognition_protocol.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

fs::path g_data;
sim::FaceSets g_sets;
std::string g_sections;
std::string g_people_sets;  // --sets, as given (empty: every set)

struct Config {
  int banks;
  track::BankSplit split;
  std::string name() const {
    return banks == 1 ? std::string("1") : fmt::format("{} ({})", banks, track::to_string(split));
  }
};

std::string first_lock_text(std::vector<int> firsts, int never) {
  if (firsts.empty()) return fmt::format("- ({} never)", never);
  std::sort(firsts.begin(), firsts.end());
  const double mean = std::accumulate(firsts.begin(), firsts.end(), 0.0) / static_cast<double>(firsts.size());
  return fmt::format("{} / {:.2f} / {}{}", firsts[firsts.size() / 2], mean, firsts.back(),
                     never > 0 ? fmt::format(" ({} never)", never) : "");
}

void protocol(const std::vector<int>& who, int frames) {
  const std::vector<Config> configs = {{1, track::BankSplit::kTime},
                                       {2, track::BankSplit::kTime},
                                       {3, track::BankSplit::kTime},
                                       {2, track::BankSplit::kAppearance},
                                       {3, track::BankSplit::kAppearance}};
  struct Row {
    int runs = 0, frames = 0, right = 0, wrong = 0, fp_runs = 0, never = 0, banks = 0;
    std::vector<int> firsts;
  };
  std::string t = fmt::format(
      "| banks per side (split) | people of | runs | banks made (mean) | frames | locked on the user (lock "
      "rate) | wrong locks | runs with a wrong lock | first lock, frames (median / mean / worst) |\n"
      "|---|---|---:|---:|---:|---:|---:|---:|---:|\n");
  std::string per_person;
  std::map<std::string, std::vector<std::string>> person_cells;  // identity -> per config "right/first"
  for (const Config& c : configs) {
    eval::ProtocolOptions o;
    o.frames = frames;
    o.banks = c.banks;
    o.bank_split = c.split;
    fmt::print(stderr, "bench_banks: protocol, {} bank(s) per side, {} people\n", c.name(), who.size());
    const eval::ProtocolResult res = eval::run_recognizer_protocol(g_sets, g_data, who, o);
    std::map<std::string, Row> by_set;
    Row all;
    for (const eval::PersonRun& r : res.runs) {
      for (Row* row : {&by_set[r.set], &all}) {
        ++row->runs;
        row->frames += r.frames;
        row->right += r.right;
        row->wrong += r.wrong;
        row->fp_runs += r.false_positive();
        row->banks += r.banks;
        if (r.first_lock >= 0) {
          row->firsts.push_back(r.first_lock);
        } else {
          ++row->never;
        }
      }
      person_cells[r.identity].push_back(
          fmt::format("{}{}", r.right, r.wrong > 0 ? fmt::format(" ({} wrong)", r.wrong) : ""));
    }
    const auto line = [&](const std::string& set, const Row& r) {
      t += fmt::format("| {} | {} | {} | {:.2f} | {} | {} ({:.1f} %) | {} | {} | {} |\n", c.name(), set,
                       r.runs, r.runs > 0 ? static_cast<double>(r.banks) / r.runs : 0.0, r.frames, r.right,
                       r.frames > 0 ? 100.0 * r.right / r.frames : 0.0, r.wrong, r.fp_runs,
                       first_lock_text(r.firsts, r.never));
    };
    for (const auto& [set, r] : by_set) line(set, r);
    line("**all**", all);
  }
  std::string hdr = "| person |";
  std::string sep = "|---|";
  for (const Config& c : configs) {
    hdr += fmt::format(" K = {} |", c.name());
    sep += "---:|";
  }
  per_person = hdr + "\n" + sep + "\n";
  for (const auto& [id, cells] : person_cells) {
    per_person += "| " + id + " |";
    for (const std::string& cell : cells) per_person += " " + cell + " |";
    per_person += "\n";
  }
  const std::string text = fmt::format(
      "### Lock rate and first lock ({} split, recognizer-only protocol{})\n\n{} people of the {} split "
      "(an even spread over {}), one run each of {} frames at 320x240 with 3-5 others of the "
      "split in view; per person a profile from the person's 512-frame training with K banks per side, "
      "then every frame recognized afresh (both cameras, three levels, background test against the empty "
      "rig, recognition threshold 9 %, the default config). The same scenes for every K.\n\n{}\n"
      "Frames locked on the user per person (of {}):\n\n{}\n",
      sim::to_string(g_sets.split), g_people_sets.empty() ? "" : ", " + g_people_sets, who.size(),
      sim::to_string(g_sets.split), g_people_sets.empty() ? "its face sets" : "the sets " + g_people_sets,
      frames, t, frames, per_person);
  fmt::print("{}", text);
  g_sections += text;
}

// The timed recognition frames: 20 scenes at 320x240 with their rigs and pyramids, and a tracker per K.
struct TimedScene {
  sim::HardScene scene;
  track::ImagePyramid left, right;
  std::map<int, track::Profile> profiles;  // by K
  std::map<int, std::unique_ptr<track::Tracker>> trackers;
};
std::vector<std::unique_ptr<TimedScene>> g_timed;

void prepare_timed() {
  sim::HardSceneMaker maker(g_sets, g_data);
  sim::HardSceneRequest req;
  req.vga_share = 0;
  req.min_others = 3;
  req.max_others = 5;
  for (int i = 0; i < 20; ++i) {
    auto ts = std::make_unique<TimedScene>();
    ts->scene = maker.make(910000 + static_cast<uint64_t>(i), 0, req);
    const sim::HardScene& s = ts->scene;
    track::CameraFrontEnd front(s.image, std::nullopt, std::nullopt);
    front.process(s.frame[0], ts->left);
    front.process(s.frame[1], ts->right);
    for (auto* p : {&ts->left, &ts->right})
      for (auto& m : p->level) m = m.clone();
    sim::RigConfig rc;
    rc.size = s.image;
    const calib::Rectification rect = calib::rectify(sim::Rig(rc).calibration());
    track::Background bg;
    bg.left = s.empty[0].clone();
    bg.right = s.empty[1].clone();
    bg.frames = 1;
    for (int k = 1; k <= 3; ++k) {
      track::Profile& p = ts->profiles[k];
      p.user = "timed";
      p.face = s.window;
      const int w = s.window.width, h = s.window.height;
      track::train_banks(p, net::SomBank(w, h, s.training[0]), net::SomBank(w, h, s.training[1]), k,
                         track::BankSplit::kTime, 1);
      ts->trackers[k] = std::make_unique<track::Tracker>(p, track::TrackerConfig{}, rect.Q, s.image, bg);
      ts->trackers[k]->process(0, ts->left, ts->right);  // the scans' first-frame set-up
    }
    g_timed.push_back(std::move(ts));
  }
}

void bm_banks(benchmark::State& state, int k) {
  size_t i = 0;
  uint64_t evaluations = 0;
  for (auto _ : state) {
    TimedScene& ts = *g_timed[i++ % g_timed.size()];
    track::Tracker& t = *ts.trackers.at(k);
    t.reset();
    const track::Pose p = t.process(1, ts.left, ts.right);
    evaluations += p.evaluations;
    benchmark::DoNotOptimize(p.confidence);
  }
  state.counters["evaluations"] =
      benchmark::Counter(static_cast<double>(evaluations) / static_cast<double>(state.iterations()));
}

class Collecting : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ms, cpu_ms, evaluations;
  int repetitions = 1;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration && repetitions <= 1;
      if (!median && !single) continue;
      const std::string name = r.run_name.function_name;
      ms[name] = r.GetAdjustedRealTime() / 1e6;
      cpu_ms[name] = r.GetAdjustedCPUTime() / 1e6;
      auto it = r.counters.find("evaluations");
      if (it != r.counters.end()) evaluations[name] = it->second;
    }
  }
};

std::string timing_table(const Collecting& c, const std::string& load_before) {
  std::string t = fmt::format(
      "### Recognition time by banks per side (Google Benchmark)\n\nMachine: {}. Load average before "
      "the timing: {}; after: {}. One recognition frame (Tracker::reset, then process: both cameras, "
      "three levels, every bank, the background test) on one thread, 20 {}-split scenes at 320x240 in "
      "turn, time split; medians of {} repetitions; ratios against K = 1 of the same run. Wall time on "
      "this shared machine includes waiting for a core: the CPU column is the work.\n\n"
      "| banks per side | wall ms per frame | x K = 1, wall | CPU ms per frame | x K = 1, CPU | windows "
      "scored per frame |\n|---:|---:|---:|---:|---:|---:|\n",
      profiling::describe_machine(), load_before, headtrack::bench::load_average(),
      sim::to_string(g_sets.split), c.repetitions);
  const std::string base = "banks/1";
  for (int k = 1; k <= 3; ++k) {
    const std::string name = fmt::format("banks/{}", k);
    if (!c.ms.count(name)) continue;
    t += fmt::format("| {} | {:.3f} | {:.2f} | {:.3f} | {:.2f} | {:.0f} |\n", k, c.ms.at(name),
                     c.ms.count(base) ? c.ms.at(name) / c.ms.at(base) : 0.0, c.cpu_ms.at(name),
                     c.cpu_ms.count(base) ? c.cpu_ms.at(name) / c.cpu_ms.at(base) : 0.0,
                     c.evaluations.count(name) ? c.evaluations.at(name) : 0.0);
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string results, split = "report", sets;
  int people = 30, frames = 30;
  bool do_protocol = true;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--split=", 0) == 0) {
      split = a.substr(8);
    } else if (a.rfind("--people=", 0) == 0) {
      people = std::stoi(a.substr(9));
    } else if (a.rfind("--frames=", 0) == 0) {
      frames = std::stoi(a.substr(9));
    } else if (a.rfind("--sets=", 0) == 0) {
      sets = "," + a.substr(7) + ",";
      g_people_sets = a.substr(7);
    } else if (a == "--skip-protocol") {
      do_protocol = false;
    } else {
      args.push_back(argv[i]);
    }
  }
  if (split != "report" && split != "tune") {
    fmt::print(stderr, "bench_banks: --split={}: report or tune\n", split);
    return 2;
  }
  g_data = headtrack::bench::data_folder(HEADTRACK_DATA_DEFAULT);
  g_sets = sim::load_face_sets(g_data, split == "tune" ? sim::FaceSplit::kTune : sim::FaceSplit::kReport);
  for (const auto& m : g_sets.missing) fmt::print(stderr, "bench_banks: left out: {}\n", m);
  if (g_sets.people.empty()) {
    fmt::print(stderr, "bench_banks: no faces of the {} split under {} (set HEADTRACK_DATA)\n", split,
               g_data.string());
    return 1;
  }
  try {
    std::vector<int> who;
    for (size_t i = 0; i < g_sets.people.size(); ++i)
      if (sets.empty() || sets.find("," + g_sets.people[i].set + ",") != std::string::npos)
        who.push_back(static_cast<int>(i));
    if (people > 0 && people < static_cast<int>(who.size())) {
      std::vector<int> pick;  // an even spread over the split's sets (they are listed set by set)
      pick.reserve(static_cast<size_t>(people));
      for (int k = 0; k < people; ++k)
        pick.push_back(who[static_cast<size_t>(k) * who.size() / static_cast<size_t>(people)]);
      who = pick;
    }
    if (who.empty()) {
      fmt::print(stderr, "bench_banks: no people of the sets {} in the {} split\n", sets, split);
      return 1;
    }
    const std::string load_start = headtrack::bench::load_average();
    if (do_protocol) protocol(who, frames);
    cv::setNumThreads(1);
    prepare_timed();
    for (int k = 1; k <= 3; ++k)
      benchmark::RegisterBenchmark(fmt::format("banks/{}", k).c_str(), bm_banks, k);
    int n = static_cast<int>(args.size());
    benchmark::Initialize(&n, args.data());
    if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
    Collecting rep;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("--benchmark_repetitions=", 0) == 0) rep.repetitions = std::max(1, std::stoi(a.substr(24)));
    }
    const std::string load_timing = headtrack::bench::load_average();
    benchmark::RunSpecifiedBenchmarks(&rep);
    g_sections += timing_table(rep, load_timing);
    fmt::print("{}", timing_table(rep, load_timing));
    g_sections = fmt::format("Load average (1, 5, 15 min) at the start: {}; at the end: {}.\n\n", load_start,
                             headtrack::bench::load_average()) +
                 g_sections;
    if (!results.empty()) {
      headtrack::bench::write_results_section(
          results, "bench-banks-" + split + (g_people_sets.empty() ? "" : "-" + g_people_sets),
          fmt::format("## Several recognizers per side, {} split{} (bench/bench_banks, issue 17 item 4)\n\n",
                      split, g_people_sets.empty() ? "" : ", " + g_people_sets) +
              g_sections);
      fmt::print("wrote {}\n", results);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_banks: {}\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
