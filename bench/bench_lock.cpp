// How fast the tracker locks (issue 13 item 2), on the hard scenes (trials/lock_grid.hpp): a static face
// at every position of a fine grid (1 mm steps over +-10 mm around several points) and a coarse one
// (10 cm steps over the shared view), locked within 2 frames at 99 % or more of them; and a user walking
// out of view and back, locked again within 2 frames of being fully back. Counts, not time.
//
//   bench_lock [--results=bench/RESULTS.md] [--split=tune|report|both] [--per-set=N] [--fine-points=N]
//              [--reach=MM] [--relock-runs=N] [--vga-share=X] [--seed=N] [--no-diagnose]
//              [--background-search]   (the tracker config's background_search, off by default)
//
// --per-set people of each face set of the split (spread over the set; a video set has one), each with
// its own scene run (seed mixed with the person). Both splits by default: the tune split first (what
// any change was tuned on), then the held-out report split (never tuned on). --results writes the
// tables between <!-- bench-lock:begin --> and <!-- bench-lock:end -->.
#include <fmt/format.h>

#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "profiling/machine.hpp"
#include "results_section.hpp"
#include "sim/face_sets.hpp"
#include "sim_material.hpp"
#include "trials/lock_grid.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

// `per_set` people of each set, spread evenly over the set's identities (they are listed set by set).
std::vector<int> pick_people(const sim::FaceSets& sets, int per_set) {
  std::map<std::string, std::vector<int>> by_set;
  for (size_t i = 0; i < sets.people.size(); ++i) by_set[sets.people[i].set].push_back(static_cast<int>(i));
  std::vector<int> who;
  for (const auto& [set, ids] : by_set) {
    const size_t n = std::min(ids.size(), static_cast<size_t>(per_set));
    for (size_t k = 0; k < n; ++k) who.push_back(ids[k * ids.size() / n]);
  }
  return who;
}

}  // namespace

int run(int argc, char** argv) {
  std::string results, split = "both";
  int per_set = 3;
  eval::LockGridOptions o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    try {
      const auto value = [&](const char* flag) -> std::optional<std::string> {
        const std::string f = std::string(flag) + "=";
        if (a.rfind(f, 0) == 0) return a.substr(f.size());
        return std::nullopt;
      };
      if (const auto v = value("--results")) {
        results = *v;
      } else if (const auto sp = value("--split")) {
        split = *sp;
      } else if (const auto n = value("--per-set")) {
        per_set = std::stoi(*n);
      } else if (const auto fp = value("--fine-points")) {
        o.fine_points = std::stoi(*fp);
      } else if (const auto mm = value("--reach")) {
        o.fine_reach_mm = std::stod(*mm);
      } else if (const auto rr = value("--relock-runs")) {
        o.relock_runs = std::stoi(*rr);
      } else if (const auto vg = value("--vga-share")) {
        o.vga_share = std::stod(*vg);
      } else if (const auto sd = value("--seed")) {
        o.seed = std::stoull(*sd);
      } else if (a == "--background-search") {
        o.tracker.background_search = true;
      } else if (a == "--no-diagnose") {
        o.diagnose = false;
      } else {
        fmt::print(stderr, "bench_lock: unknown argument '{}'\n", a);
        return 2;
      }
    } catch (const std::logic_error&) {  // std::stoi and friends
      fmt::print(stderr, "bench_lock: {}: not a number\n", a);
      return 2;
    }
  }
  if (split != "tune" && split != "report" && split != "both") {
    fmt::print(stderr, "bench_lock: --split must be tune, report or both, not '{}'\n", split);
    return 2;
  }
  const fs::path data = bench::data_folder(HEADTRACK_DATA_DEFAULT);
  if (o.tracker.background_search) fmt::print("bench_lock: background_search on\n");
  const std::string load_before = bench::load_average();
  const auto t0 = std::chrono::steady_clock::now();
  std::string body = fmt::format(
      "Machine: {}. `bench_lock{}{}`: {} people of each face set a split, each a profile from their own "
      "hard-scene training (512 frames a camera), the tracker as it runs (both cameras, three levels, "
      "background test against the empty rig, recognition threshold {:.0f} %). A position is locked when "
      "one of its first frames is located on the user (within half the face window of the true centre); "
      "the tracker forgets everything before each position; each frame of a position is the same scene "
      "with fresh sensor noise. Fine-grid points: the sweet spot at the trained size and at 1.2x, a quarter "
      "of the shared view in from its top-left corner (1x) and its bottom-right corner (1.1x); the view, "
      "roll (up to 15 degrees) and 0-3 others fixed around a point. Coarse grid: each position its own "
      "view, roll and others. {:.0f} % of the runs at 640x480. Goal (issue 13 item 2): 99 % of the "
      "positions locked within 2 frames; re-locked within 2 frames of being fully back in view.\n\n",
      profiling::describe_machine(), results.empty() ? "" : " --results=" + results,
      fmt::format(" --split={} --per-set={} --fine-points={} --reach={:g} --relock-runs={}{}", split, per_set,
                  o.fine_points, o.fine_reach_mm, o.relock_runs,
                  o.tracker.background_search ? " --background-search" : ""),
      per_set, o.tracker.recognition_threshold, 100 * o.vga_share);
  try {
    for (const sim::FaceSplit s : {sim::FaceSplit::kTune, sim::FaceSplit::kReport}) {
      if (split != "both" && split != sim::to_string(s)) continue;
      const sim::FaceSets sets = sim::load_face_sets(data, s);
      for (const auto& m : sets.missing) fmt::print(stderr, "bench_lock: left out: {}\n", m);
      if (sets.people.empty()) {
        fmt::print(stderr, "bench_lock: no faces of the {} split under {} (set HEADTRACK_DATA)\n",
                   sim::to_string(s), data.string());
        return 1;
      }
      const std::vector<int> who = pick_people(sets, per_set);
      const auto ts = std::chrono::steady_clock::now();
      const eval::LockGridResult r = eval::run_lock_grid(sets, data, who, o);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
      const std::string t = fmt::format("### {} split ({} people, {:.0f} s)\n\n{}",
                                        s == sim::FaceSplit::kTune ? "Tune" : "Report (held out)", who.size(),
                                        secs, eval::lock_grid_tables(r));
      fmt::print("{}", t);
      std::fflush(stdout);
      body += t;
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_lock: {}\n", e.what());
    return 1;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  body += fmt::format("Load average (1, 5, 15 min) at the start: {}; at the end: {}; {:.0f} s in all.\n\n",
                      load_before, bench::load_average(), secs);
  if (!results.empty()) {
    bench::write_results_section(
        results, "bench-lock",
        "## Locking a static and a returning user (bench/bench_lock, issue 13 item 2)\n\n" + body);
    fmt::print("wrote {}\n", results);
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_lock: {}\n", e.what());  // a number that does not parse, or worse
    return 2;
  }
}
