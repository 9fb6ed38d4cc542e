// The thesis's measures (5.3) of a poses file of `headtrack track` against the simulator's exact truth.
//
// Definitions (the same text is in `headtrack eval --help`):
//  Universe: the frames of truth.csv. A frame with no pose counts as "not located".
//  Target visible: truth's `visible` of person 1 (its face centre is in both images and labelled
//    person 1 there: the tracker needs both images for a 3D position).
//  Located: the pose's `located` (a face window was reported); "locked" means located.
//  Classification of a located pose: the label map of its tracked side at its centre pixel
//    (centre_x, centre_y rounded to the nearest pixel; outside the image: background):
//      correct lock = label 1 (the target), wrong face = label k > 1, non-face = label 0.
//    Without label maps (fallback, reported as such): correct if the centre lies in the target's face
//    box in that image (|cx - left_x| <= face_w/2 and |cy - left_y| <= face_h/2, or right_x/right_y
//    for the right side) and the target has any share of that image (fraction_<side> > 0); otherwise
//    wrong face if it lies in another person's box (same rule); otherwise non-face. Occlusion between
//    people is then not seen exactly.
//  Tracker performance rate (5.3.4) = correct locks in target-visible frames / target-visible frames.
//  Correct-lock rate = correct locks in target-visible frames / located target-visible frames.
//  Wrong-face rate = wrong-face frames / all frames. Non-face rate = non-face frames / all frames.
//  Time to first lock: from the first target-visible frame to the first correct lock at or after it,
//    in frames and in seconds (truth's time_s); absent if there is none.
//  Measured frames (for everything below): correct locks with a valid 3D position (`valid`).
//  Static segments: maximal runs of at least 2 consecutive frames where the target's truth position is
//    constant (within 1e-3 mm). The first `settle_frames` frames of each are skipped (the median of
//    the last four positions needs 3 frames to leave the old position, the tracker one or two to move
//    its window); a segment with fewer than `min_static_frames` measured frames left is not reported.
//  Absolute error, per segment ("mark"): the truth position, n measured frames, and the mean of
//    (smoothed - truth) per axis. Worst: max over marks of |mean error| per axis, and of its norm.
//  Static precision (5.3.9), the thesis's definition: the tracker's output at each ruler mark compared
//    with the ruler, after the coordinate centre has been moved onto the head at the reference mark
//    (the thesis re-calibrates so that the dummy at the sweet spot reads (0, 0, 0), then moves it in
//    10 cm steps and compares). Reference mark: of the measured marks, the one nearest (Euclidean) to
//    the per-axis median of their truth positions (the centre of the ruler), the earliest on a tie.
//    Every mark at that same truth position is a reference mark; the origin is the per-axis median of
//    their absolute errors. Per mark: (mean smoothed - truth) - origin, i.e. the tracker's
//    displacement from the origin minus the ruler's, per axis; worst: max over the marks that are not
//    reference marks of |that| per axis, and of its norm. Needs a measured mark away from the
//    reference position (with one position there is no ruler displacement; the absolute error still is).
//    The worst is over the marks where the target's whole face box is inside both images (the thesis
//    measures inside the cameras' combined field of view; a face cut by the image border cannot be
//    centred in a face window); the worst over every mark is reported beside it.
//    A constant offset between the reported head point and the truth's face centre cancels here; a
//    wrong scale or a position-dependent error does not.
//  Static jitter (5.3.7), per segment: max over its measured frames of |smoothed - mean(smoothed)| per
//    axis; worst: max over marks.
//  Dynamic jitter (5.3.8), on moving segments (maximal runs of frames that are in no static segment,
//    settling frames excluded): e = smoothed - truth on measured frames; the deviation of e from its
//    running median (centred, `median_window` measured frames, cut at the segment's ends); max and p95
//    of |deviation| per axis over all moving segments. A running median, not the segment's median,
//    because the smoother's lag (about 1.5 frames of motion) changes with the speed along a sweep: a
//    segment median would count that slow change of bias as jitter.
//  Resolution (5.3.10): from the rig (f px, baseline b mm) at the minimum, median and maximum truth
//    depth z of the measured frames: x and y z/f mm per pixel, z z^2/(b f) mm per pixel of disparity
//    (the matcher's sub-pixel refinement is continuous, so no sub-pixel step multiplies it). Smallest
//    output step: on moving segments, the smallest non-zero |change| of the smoothed position between
//    consecutive frames that are both measured, per axis.
//  Depth error: median and p95 of |z - truth z| over measured frames, smoothed and raw.
//  Median: the middle value, or the mean of the two middle values. p95: nearest rank, the
//    ceil(0.95 n)-th smallest value.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "eval/truth.hpp"

namespace headtrack::eval {

struct EvalConfig {
  int settle_frames = 5;
  int min_static_frames = 2;
  int median_window = 9;  // odd
  int target = 1;         // the truth person measured (1: the target user; evaluate_users: each user's)
};

enum class Lock { kNotLocated, kCorrect, kWrongFace, kNonFace };
const char* to_string(Lock l);

using Vec3 = std::array<double, 3>;

struct StaticMark {
  int64_t first_frame = 0, last_frame = 0;  // the segment, settling frames included
  Vec3 truth_mm{};
  int n = 0;                           // measured frames after settling
  Vec3 mean_error_mm{};                // absolute: mean smoothed - truth
  std::optional<Vec3> ruler_error_mm;  // 5.3.9: displacement from the reference mark vs the ruler's
  Vec3 jitter_mm{};
  bool face_inside = true;  // the target's whole face box is inside both images at this mark
};

struct DepthError {
  int n = 0;
  double median_mm = 0, p95_mm = 0, raw_median_mm = 0, raw_p95_mm = 0;
};

struct ResolutionAt {
  double z_mm = 0, xy_mm_per_px = 0, z_mm_per_px = 0;
};

struct Evaluation {
  bool by_labels = false;
  EvalConfig config;
  int frames = 0, frames_without_pose = 0, target_visible = 0, located = 0;
  int correct = 0, wrong_face = 0, non_face = 0, not_located = 0;  // over all frames
  int correct_visible = 0, located_visible = 0;                    // in target-visible frames
  std::optional<double> tracker_performance, correct_lock_rate, wrong_face_rate, non_face_rate;
  std::optional<int64_t> first_visible_frame, first_lock_frame;
  std::optional<int64_t> time_to_lock_frames;
  std::optional<double> time_to_lock_s;
  std::vector<StaticMark> marks;
  std::optional<Vec3> worst_static_error_mm, worst_static_jitter_mm;
  std::optional<double> worst_static_error_norm_mm;
  std::optional<size_t> reference_mark;        // index into marks: the ruler's origin (5.3.9)
  int reference_marks = 0;                     // how many marks are at the reference position
  std::optional<Vec3> worst_precision_any_mm;  // 5.3.9 over every mark, faces cut by the border too
  std::optional<double> worst_precision_any_norm_mm;
  std::optional<Vec3> worst_precision_mm;  // 5.3.9, over the marks other than the reference
  std::optional<double> worst_precision_norm_mm;
  int moving_segments = 0, dynamic_n = 0;
  std::optional<Vec3> dynamic_max_mm, dynamic_p95_mm;
  RigInfo rig;
  std::vector<ResolutionAt> resolution;  // at min, median, max depth
  std::optional<Vec3> smallest_step_mm;  // an axis with no non-zero step reads 0
  DepthError depth;
  std::vector<Lock> per_frame;  // in truth frame order
  // The person a located pose lies on (its label, or the box it is in): 0 none, -1 not located.
  std::vector<int> per_frame_person;
};

// labels: null for the face-box fallback. Throws std::invalid_argument on a bad config.
Evaluation evaluate(const Truth& truth, const std::vector<track::Pose>& poses, LabelLookup* labels,
                    const EvalConfig& config = {});

double median(std::vector<double> v);

// A poses file of several users (track --user all|LIST, --max-users N): each user measured against the
// truth person of the same name (scene files name people: `name: s11`), on that user's rows.
struct UserEvaluation {
  std::string user;
  int person = 0;  // the truth person
  Evaluation eval;
  // Identity swaps: located frames on the face of another user of the file (their truth person).
  int swapped = 0;
};
// Throws io::InputError naming the poses file when a user has no truth person of that name.
std::vector<UserEvaluation> evaluate_users(const Truth& truth, const PoseFile& poses, LabelLookup* labels,
                                           const EvalConfig& config = {});

// The 3D error of the smoothed position against the truth over the frames `e` counts as correct locks
// with a 3D position: its median in mm, and how many frames there were (0: none, median 0).
struct PositionError {
  double median_mm = 0;
  int frames = 0;
};
PositionError position_error(const Truth& truth, const std::vector<track::Pose>& poses, const Evaluation& e);
double p95(std::vector<double> v);

// The report: a table for people, or JSON (schema "headtrack-eval/1", documented in report.cpp and
// `headtrack eval --help`).
std::string format_table(const Evaluation& e);
std::string format_json(const Evaluation& e);

}  // namespace headtrack::eval
