// The report of `headtrack eval`: a table, or JSON with this stable schema ("headtrack-eval/1"):
//   {"schema": "headtrack-eval/1", "classification": "labels"|"face-boxes",
//    "config": {"settle_frames", "min_static_frames", "median_window"},
//    "frames", "frames_without_pose", "target_visible_frames", "located_frames",
//    "counts": {"correct", "wrong_face", "non_face", "not_located", "correct_visible", "located_visible"},
//    "rates": {"tracker_performance", "correct_lock", "wrong_face", "non_face"},   (fractions 0..1)
//    "time_to_first_lock": {"first_visible_frame", "first_lock_frame", "frames", "seconds"},
//    "static": {"marks": [{"first_frame", "last_frame", "truth_mm": [x,y,z], "n",
//                          "mean_error_mm": [x,y,z] (absolute), "ruler_error_mm": [x,y,z] (5.3.9),
//                          "jitter_mm": [x,y,z],
//                          "face_inside" (the whole face box inside both images)}],
//               "worst_error_mm": [x,y,z], "worst_error_norm_mm" (absolute),
//               "reference_mark" (index of the first), "reference_marks" (how many at its position),
//               "precision_any_mm", "precision_any_norm_mm" (every mark),
//               "precision_mm": [x,y,z], "precision_norm_mm" (5.3.9, the
//               ruler displacements from the reference mark, over the marks whose face is inside
//               both images; null without such a mark away from the reference position),
//               "worst_jitter_mm": [x,y,z]},
//    "dynamic": {"segments", "n", "max_mm": [x,y,z], "p95_mm": [x,y,z]},
//    "resolution": {"focal_px", "baseline_mm",
//                   "at": [{"z_mm", "xy_mm_per_px", "z_mm_per_px_disparity"}] (min, median, max depth),
//                   "smallest_step_mm": [x,y,z]},
//    "depth_error": {"n", "median_mm", "p95_mm", "raw_median_mm", "raw_p95_mm"}}
// A measure without data (no visible frame, no static segment, ...) is null; all lengths in mm.
#include <fmt/format.h>

#include "eval/evaluation.hpp"

namespace headtrack::eval {

namespace {

std::string num(double v) {
  return fmt::format("{}", v);
}
template <typename T>
std::string opt(const std::optional<T>& v) {
  return v ? fmt::format("{}", *v) : "null";
}
std::string arr(const Vec3& v) {
  return fmt::format("[{}, {}, {}]", v[0], v[1], v[2]);
}
std::string opt_arr(const std::optional<Vec3>& v) {
  return v ? arr(*v) : "null";
}
std::string pct(const std::optional<double>& v) {
  return v ? fmt::format("{:.2f} %", 100 * *v) : "n/a";
}
std::string mm3(const Vec3& v, int precision = 2) {
  return fmt::format("{:+8.{}f} {:+8.{}f} {:+8.{}f}", v[0], precision, v[1], precision, v[2], precision);
}

}  // namespace

std::string format_json(const Evaluation& e) {
  std::string j = "{\n";
  j += "  \"schema\": \"headtrack-eval/1\",\n";
  j += fmt::format("  \"classification\": \"{}\",\n", e.by_labels ? "labels" : "face-boxes");
  j += fmt::format(
      "  \"config\": {{\"settle_frames\": {}, \"min_static_frames\": {}, \"median_window\": {}}},\n",
      e.config.settle_frames, e.config.min_static_frames, e.config.median_window);
  j += fmt::format(
      "  \"frames\": {}, \"frames_without_pose\": {}, \"target_visible_frames\": {}, \"located_frames\": "
      "{},\n",
      e.frames, e.frames_without_pose, e.target_visible, e.located);
  j += fmt::format(
      "  \"counts\": {{\"correct\": {}, \"wrong_face\": {}, \"non_face\": {}, \"not_located\": {}, "
      "\"correct_visible\": {}, \"located_visible\": {}}},\n",
      e.correct, e.wrong_face, e.non_face, e.not_located, e.correct_visible, e.located_visible);
  j += fmt::format(
      "  \"rates\": {{\"tracker_performance\": {}, \"correct_lock\": {}, \"wrong_face\": {}, \"non_face\": "
      "{}}},\n",
      opt(e.tracker_performance), opt(e.correct_lock_rate), opt(e.wrong_face_rate), opt(e.non_face_rate));
  j += fmt::format(
      "  \"time_to_first_lock\": {{\"first_visible_frame\": {}, \"first_lock_frame\": {}, \"frames\": {}, "
      "\"seconds\": {}}},\n",
      opt(e.first_visible_frame), opt(e.first_lock_frame), opt(e.time_to_lock_frames), opt(e.time_to_lock_s));
  j += "  \"static\": {\"marks\": [";
  for (size_t i = 0; i < e.marks.size(); ++i) {
    const StaticMark& m = e.marks[i];
    j += fmt::format(
        "{}\n    {{\"first_frame\": {}, \"last_frame\": {}, \"truth_mm\": {}, \"n\": {}, \"mean_error_mm\": "
        "{}, \"ruler_error_mm\": {}, \"jitter_mm\": {}, "
        "\"face_inside\": {}}}",
        i == 0 ? "" : ",", m.first_frame, m.last_frame, arr(m.truth_mm), m.n, arr(m.mean_error_mm),
        opt_arr(m.ruler_error_mm), arr(m.jitter_mm), m.face_inside);
  }
  j += fmt::format(
      "{}],\n    \"worst_error_mm\": {}, \"worst_error_norm_mm\": {}, \"reference_mark\": {}, "
      "\"reference_marks\": {}, \"precision_any_mm\": {}, \"precision_any_norm_mm\": {}, \"precision_mm\": "
      "{}, \"precision_norm_mm\": {}, \"worst_jitter_mm\": "
      "{}}},\n",
      e.marks.empty() ? "" : "\n  ", opt_arr(e.worst_static_error_mm), opt(e.worst_static_error_norm_mm),
      opt(e.reference_mark), e.reference_marks, opt_arr(e.worst_precision_any_mm),
      opt(e.worst_precision_any_norm_mm), opt_arr(e.worst_precision_mm), opt(e.worst_precision_norm_mm),
      opt_arr(e.worst_static_jitter_mm));
  j += fmt::format("  \"dynamic\": {{\"segments\": {}, \"n\": {}, \"max_mm\": {}, \"p95_mm\": {}}},\n",
                   e.moving_segments, e.dynamic_n, opt_arr(e.dynamic_max_mm), opt_arr(e.dynamic_p95_mm));
  j += fmt::format("  \"resolution\": {{\"focal_px\": {}, \"baseline_mm\": {}, \"at\": [",
                   num(e.rig.focal_px), num(e.rig.baseline_mm));
  for (size_t i = 0; i < e.resolution.size(); ++i) {
    const ResolutionAt& r = e.resolution[i];
    j += fmt::format("{}{{\"z_mm\": {}, \"xy_mm_per_px\": {}, \"z_mm_per_px_disparity\": {}}}",
                     i == 0 ? "" : ", ", r.z_mm, r.xy_mm_per_px, r.z_mm_per_px);
  }
  j += fmt::format("], \"smallest_step_mm\": {}}},\n", opt_arr(e.smallest_step_mm));
  if (e.depth.n > 0) {
    j += fmt::format(
        "  \"depth_error\": {{\"n\": {}, \"median_mm\": {}, \"p95_mm\": {}, \"raw_median_mm\": {}, "
        "\"raw_p95_mm\": {}}}\n",
        e.depth.n, e.depth.median_mm, e.depth.p95_mm, e.depth.raw_median_mm, e.depth.raw_p95_mm);
  } else {
    j += "  \"depth_error\": {\"n\": 0, \"median_mm\": null, \"p95_mm\": null, \"raw_median_mm\": null, "
         "\"raw_p95_mm\": null}\n";
  }
  j += "}\n";
  return j;
}

std::string format_table(const Evaluation& e) {
  std::string t;
  t += fmt::format("classification: {}\n", e.by_labels ? "label maps at the pose's centre pixel"
                                                       : "FALLBACK: no label maps, the target's face box "
                                                         "(occlusion between people not seen)");
  t += fmt::format("frames {}  (without pose {}), target visible {}, located {}\n", e.frames,
                   e.frames_without_pose, e.target_visible, e.located);
  t += fmt::format("  correct {}  wrong face {}  non-face {}  not located {}\n", e.correct, e.wrong_face,
                   e.non_face, e.not_located);
  t += fmt::format("tracker performance rate  {:>9}  ({} correct of {} target-visible frames)\n",
                   pct(e.tracker_performance), e.correct_visible, e.target_visible);
  t += fmt::format("correct-lock rate         {:>9}  ({} of {} located target-visible frames)\n",
                   pct(e.correct_lock_rate), e.correct_visible, e.located_visible);
  t += fmt::format("wrong-face rate           {:>9}  (of all frames)\n", pct(e.wrong_face_rate));
  t += fmt::format("non-face rate             {:>9}  (of all frames)\n", pct(e.non_face_rate));
  if (e.time_to_lock_frames) {
    t +=
        fmt::format("time to first lock        {} frames, {:.3f} s (first visible frame {}, first lock {})\n",
                    *e.time_to_lock_frames, *e.time_to_lock_s, *e.first_visible_frame, *e.first_lock_frame);
  } else {
    t += "time to first lock        never\n";
  }
  t += fmt::format(
      "static marks, settling skip {} frames: absolute error (mean smoothed - truth), static precision "
      "(5.3.9: displacement from the reference mark * vs the ruler's) and jitter (5.3.7):\n",
      e.config.settle_frames);
  if (e.marks.empty()) {
    t += "  no static segment\n";
  } else {
    t += "  frames        truth x,y,z mm             n   absolute error x,y,z mm    vs ruler x,y,z mm"
         "          jitter x,y,z mm\n";
    for (size_t i = 0; i < e.marks.size(); ++i) {
      const StaticMark& m = e.marks[i];
      const std::string ruler = m.ruler_error_mm ? mm3(*m.ruler_error_mm) : fmt::format("{:>26}", "-");
      t += fmt::format("  {:>5}-{:<5} {:7.1f} {:7.1f} {:7.1f} {:4}  {}  {}{} {}{}\n", m.first_frame,
                       m.last_frame, m.truth_mm[0], m.truth_mm[1], m.truth_mm[2], m.n, mm3(m.mean_error_mm),
                       ruler,
                       e.reference_mark && e.marks[*e.reference_mark].truth_mm == m.truth_mm ? "*" : " ",
                       mm3(m.jitter_mm), m.face_inside ? "" : "  face cut by the image border");
    }
    t += fmt::format("  absolute error, worst |error| {} (norm {:.2f})\n", mm3(*e.worst_static_error_mm),
                     *e.worst_static_error_norm_mm);
    if (e.worst_precision_mm) {
      const StaticMark& r = e.marks[*e.reference_mark];
      t += fmt::format(
          "  static precision (5.3.9), origin: the median error of the {} mark(s) * at {:.1f},{:.1f},{:.1f} "
          "mm\n    worst |error| vs the ruler {} (norm {:.2f}), marks with the whole face in view\n",
          e.reference_marks, r.truth_mm[0], r.truth_mm[1], r.truth_mm[2], mm3(*e.worst_precision_mm),
          *e.worst_precision_norm_mm);
      t += fmt::format("    worst |error| vs the ruler {} (norm {:.2f}), every mark\n",
                       mm3(*e.worst_precision_any_mm), *e.worst_precision_any_norm_mm);
    } else {
      t += "  static precision (5.3.9): not measured, no mark away from the reference position (it is the "
           "ruler displacement from a reference mark)\n";
    }
    t += fmt::format("  static jitter, worst {}\n", mm3(*e.worst_static_jitter_mm));
  }
  t += fmt::format("dynamic jitter (5.3.8), deviation from the running median of {} frames:\n",
                   e.config.median_window);
  if (e.dynamic_max_mm) {
    t += fmt::format("  {} segments, n {}: max {}  p95 {}\n", e.moving_segments, e.dynamic_n,
                     mm3(*e.dynamic_max_mm), mm3(*e.dynamic_p95_mm));
  } else {
    t += "  no measured moving frames\n";
  }
  t += fmt::format("resolution (5.3.10), f {:.2f} px, baseline {} mm:\n", e.rig.focal_px, e.rig.baseline_mm);
  const char* at[] = {"min", "median", "max"};
  for (size_t i = 0; i < e.resolution.size(); ++i) {
    const ResolutionAt& r = e.resolution[i];
    t += fmt::format("  {:<6} z {:7.1f} mm: x,y {:.3f} mm/px, z {:.3f} mm/px of disparity\n", at[i], r.z_mm,
                     r.xy_mm_per_px, r.z_mm_per_px);
  }
  if (e.smallest_step_mm) t += fmt::format("  smallest output step {}\n", mm3(*e.smallest_step_mm, 4));
  if (e.depth.n > 0) {
    t += fmt::format(
        "depth error |z - truth z|: median {:.2f} mm, p95 {:.2f} mm (raw: {:.2f}, {:.2f}), n {}\n",
        e.depth.median_mm, e.depth.p95_mm, e.depth.raw_median_mm, e.depth.raw_p95_mm, e.depth.n);
  } else {
    t += "depth error: no measured frames\n";
  }
  return t;
}

}  // namespace headtrack::eval
