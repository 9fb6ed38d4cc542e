// `headtrack eval`: the thesis's measures (5.3) of a poses file against the simulator's exact truth.
#include <fmt/format.h>

#include <filesystem>
#include <stdexcept>

#include "cli.hpp"
#include "eval/evaluation.hpp"
#include "eval/truth.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

// The definitions of stages/eval/evaluation.hpp, for people at the command line.
constexpr const char* kMeasures = R"(
Measures (thesis 5.3), over the frames of truth.csv (a frame without a pose counts as not located):
  target visible: truth's `visible` of person 1 (face centre in both images, labelled person 1).
  several users in the poses file (track --user all|LIST, --max-users N): each user is measured on its
    own rows against the truth person of the same name (the scene's `name:`), as that person's target;
    identity swaps: its located frames on another user's face. JSON: schema "headtrack-eval-users/1",
    users[] of {user, person, swapped_frames, eval (headtrack-eval/1)}.
  located ("locked"): the pose's `located`. A located pose is classified by the label map of its
    tracked side at its centre pixel (centre_x,centre_y rounded): label 1 correct lock, label k > 1
    wrong face, 0 non-face. Without label maps (FALLBACK, said in the output): inside the target's
    face box in that image (|c - centre| <= face size / 2) correct, inside another person's box wrong
    face, else non-face.
  tracker performance rate (5.3.4) = correct locks in target-visible frames / target-visible frames
  correct-lock rate = correct locks / located frames, both in target-visible frames
  wrong-face rate, non-face rate = wrong-face / non-face frames / all frames
  time to first lock: first target-visible frame to the first correct lock (frames, seconds)
  measured frames: correct locks with a valid 3D position. Static segments: runs of >= 2 frames with
    a constant truth position; the first --settle frames are skipped (the median of 4 needs 3 frames,
    the tracker 1-2 to move its window); fewer than --min-static measured frames: not reported.
  absolute error per mark: truth xyz, n, mean(smoothed - truth) per axis
  static precision (5.3.9): each mark's error minus the origin (the median error of the marks at the
    ruler's centre, the marks' median truth position), i.e. the tracker's displacement against the
    ruler's; the worst is over marks whose face box is inside both images, and the worst over every
    mark is shown beside it
  static jitter (5.3.7), per mark: max |smoothed - mean(smoothed)| per axis
  dynamic jitter (5.3.8): on moving segments, e = smoothed - truth; |e - running median of e| (centred,
    --median-window measured frames; a running median because the smoother's lag changes with the
    speed along a sweep), max and p95 per axis
  resolution (5.3.10): at the min/median/max measured depth, x,y z/f mm per px, z z^2/(b f) mm per px
    of disparity (truth.csv's rig; sub-pixel refinement is continuous); smallest non-zero step of the
    smoothed position between consecutive measured moving frames
  depth error: median and p95 (nearest rank) of |z - truth z|, smoothed and raw
--json: schema "headtrack-eval/1" (stages/eval/report.cpp): schema, classification, config, frames,
  frames_without_pose, target_visible_frames, located_frames, counts{}, rates{} (fractions),
  time_to_first_lock{}, static{marks[], reference_marks, precision_mm, precision_any_mm, worst_error_mm,
  worst_jitter_mm, ...},
  dynamic{segments, n, max_mm, p95_mm}, resolution{focal_px, baseline_mm, at[], smallest_step_mm},
  depth_error{n, median_mm, p95_mm, raw_median_mm, raw_p95_mm}; a measure without data is null.)";

struct EvalArgs {
  std::string truth, poses, labels, user;
  bool json = false;
  eval::EvalConfig config;
};

void run_eval(const EvalArgs& a) {
  const eval::Truth truth = eval::read_truth_csv(a.truth);
  const eval::PoseFile poses = eval::read_poses_for(a.poses, truth);
  std::unique_ptr<eval::LabelMaps> labels;
  if (!a.labels.empty()) {
    if (!fs::is_directory(a.labels)) throw Error(fmt::format("--labels {}: no such folder", a.labels));
    labels = std::make_unique<eval::LabelMaps>(a.labels, cv::Size(truth.rig.width, truth.rig.height));
  } else {
    const fs::path beside = fs::path(a.truth).parent_path() / "labels";
    if (fs::is_directory(beside)) {
      labels = std::make_unique<eval::LabelMaps>(beside, cv::Size(truth.rig.width, truth.rig.height));
    }
  }
  eval::Evaluation e;
  std::vector<eval::UserEvaluation> users;
  try {
    // Several users in the file (track --user all|LIST, --max-users): each one measured on its own.
    if (poses.users.size() > 1 || poses.rows_per_frame > 1 || !a.user.empty()) {
      users = eval::evaluate_users(truth, poses, labels.get(), a.config);
      if (!a.user.empty()) {
        std::erase_if(users, [&](const eval::UserEvaluation& u) { return u.user != a.user; });
        if (users.empty())
          throw Error(fmt::format("--user {}: no row of '{}' names this user", a.user, a.poses));
      }
    } else {
      e = eval::evaluate(truth, poses.poses, labels.get(), a.config);
    }
  } catch (const std::invalid_argument& x) {
    throw UsageError(std::string("--settle/--min-static/--median-window: ") + x.what());
  }
  if (!users.empty()) {
    if (a.json) {
      std::string s = "{\"schema\": \"headtrack-eval-users/1\", \"users\": [";
      for (size_t i = 0; i < users.size(); ++i) {
        std::string one = eval::format_json(users[i].eval);
        while (!one.empty() && (one.back() == '\n' || one.back() == ' ')) one.pop_back();
        s += fmt::format("{}{{\"user\": \"{}\", \"person\": {}, \"swapped_frames\": {}, \"eval\": {}}}",
                         i ? ", " : "", users[i].user, users[i].person, users[i].swapped, one);
      }
      fmt::print("{}]}}\n", s);
      return;
    }
    fmt::print("truth {}\nposes {} ({} users, {} row{} a frame)\nlabels {}\n", a.truth, a.poses, users.size(),
               poses.rows_per_frame, poses.rows_per_frame == 1 ? "" : "s",
               labels ? labels->dir().string() : "none (no labels/ beside truth.csv)");
    for (const auto& u : users) {
      fmt::print("\n== user {} (truth person {}): {} frames on another user's face (identity swaps)\n",
                 u.user, u.person, u.swapped);
      fmt::print("{}", eval::format_table(u.eval));
    }
    return;
  }
  if (a.json) {
    fmt::print("{}", eval::format_json(e));
  } else {
    fmt::print("truth {}\nposes {}\nlabels {}\n", a.truth, a.poses,
               labels ? labels->dir().string() : "none (no labels/ beside truth.csv)");
    fmt::print("{}", eval::format_table(e));
  }
}

void add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "Measure a poses file against the simulator's truth (thesis 5.3)");
  cmd->add_option("--truth", args->truth, "truth.csv of headtrack simulate")->required();
  cmd->add_option("--poses", args->poses, "Poses file of headtrack track --poses")->required();
  cmd->add_option("--labels", args->labels,
                  "Label maps folder (labels/left, labels/right; default: labels/ beside truth.csv)");
  cmd->add_flag("--json", args->json, "Machine-readable output (schema headtrack-eval/1)");
  cmd->add_option("--user", args->user,
                  "Measure only this user's rows, against the truth person of the same name (a poses file of "
                  "several users, or of one user who is not truth's person 1)");
  cmd->add_option("--settle", args->config.settle_frames,
                  "Frames skipped at the start of a static segment (default 5)")
      ->check(whole_at_least(0));
  cmd->add_option("--min-static", args->config.min_static_frames,
                  "Fewest measured frames for a static segment to be reported (default 2)")
      ->check(whole_at_least(1));
  cmd->add_option("--median-window", args->config.median_window,
                  "Running-median window of the dynamic jitter, odd (default 9)")
      ->check(whole_at_least(1));
  cmd->footer(kMeasures);
  cmd->callback([args] { run_eval(*args); });
}

const CommandRegistration kEvalRegistration{75, add_eval_command};

}  // namespace
}  // namespace headtrack::app
