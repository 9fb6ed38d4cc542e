#include "eval/evaluation.hpp"

#include <fmt/format.h>

#include <set>

#include "io/frame_source.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace headtrack::eval {

namespace {

constexpr double kSamePositionMm = 1e-3;

Vec3 vec(const cv::Point3d& p) {
  return {p.x, p.y, p.z};
}

bool same_position(const TruthRow& a, const TruthRow& b) {
  return std::abs(a.position_mm.x - b.position_mm.x) <= kSamePositionMm &&
         std::abs(a.position_mm.y - b.position_mm.y) <= kSamePositionMm &&
         std::abs(a.position_mm.z - b.position_mm.z) <= kSamePositionMm;
}

bool in_box(const TruthRow& r, track::Side side, const cv::Point2d& c) {
  const bool left = side == track::Side::kLeft;
  const cv::Point2d centre = left ? r.left : r.right;
  const double fraction = left ? r.fraction_left : r.fraction_right;
  return fraction > 0 && std::abs(c.x - centre.x) <= r.face_w / 2 && std::abs(c.y - centre.y) <= r.face_h / 2;
}

// The target's whole face box lies inside both images (pixel centres at integers: the image spans
// [-0.5, size - 0.5]).
bool face_inside(const TruthRow& r, const RigInfo& rig) {
  auto inside = [&](const cv::Point2d& c) {
    return c.x - r.face_w / 2 >= -0.5 && c.x + r.face_w / 2 <= rig.width - 0.5 &&
           c.y - r.face_h / 2 >= -0.5 && c.y + r.face_h / 2 <= rig.height - 0.5;
  };
  return inside(r.left) && inside(r.right);
}

// `on`: the person the pose lies on (0: none; -1: not located).
Lock classify(const track::Pose* p, const std::vector<TruthRow>& rows, LabelLookup* labels, int target,
              int& on) {
  on = -1;
  if (p == nullptr || !p->located || p->side == track::Side::kNone) return Lock::kNotLocated;
  if (labels != nullptr) {
    const cv::Point px(static_cast<int>(std::lround(p->centre.x)),
                       static_cast<int>(std::lround(p->centre.y)));
    const int l = labels->label(p->frame_id, p->side, px);
    on = l;
    return l == target ? Lock::kCorrect : l == 0 ? Lock::kNonFace : Lock::kWrongFace;
  }
  for (const TruthRow& r : rows) {
    if (r.person == target && in_box(r, p->side, p->centre)) {
      on = r.person;
      return Lock::kCorrect;
    }
  }
  for (const TruthRow& r : rows) {
    if (r.person != target && in_box(r, p->side, p->centre)) {
      on = r.person;
      return Lock::kWrongFace;
    }
  }
  on = 0;
  return Lock::kNonFace;
}

std::optional<double> ratio(int num, int den) {
  if (den == 0) return std::nullopt;
  return static_cast<double>(num) / den;
}

// Static precision as the thesis measures it (5.3.9): each mark's displacement from the reference
// mark, the tracker's against the truth's (evaluation.hpp).
void ruler_precision(Evaluation& e) {
  if (e.marks.size() < 2) return;
  Vec3 centre{};
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    for (const StaticMark& m : e.marks) v.push_back(m.truth_mm[a]);
    centre[a] = median(v);
  }
  size_t ref = 0;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < e.marks.size(); ++i) {
    const Vec3& t = e.marks[i].truth_mm;
    const double d = std::hypot(t[0] - centre[0], t[1] - centre[1], t[2] - centre[2]);
    if (d < best) {
      best = d;
      ref = i;
    }
  }
  // The origin: the median absolute error of every mark at the reference position (a ruler that
  // returns to its centre, as ruler-xyz does once per axis, gives several; one glitch among them then
  // does not move the origin of all the others).
  std::vector<size_t> at_ref;
  for (size_t i = 0; i < e.marks.size(); ++i) {
    const Vec3& t = e.marks[i].truth_mm;
    const Vec3& r = e.marks[ref].truth_mm;
    if (std::hypot(t[0] - r[0], t[1] - r[1], t[2] - r[2]) <= kSamePositionMm) at_ref.push_back(i);
  }
  Vec3 origin{};
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    for (size_t i : at_ref) v.push_back(e.marks[i].mean_error_mm[a]);
    origin[a] = median(v);
  }
  e.reference_mark = ref;
  e.reference_marks = static_cast<int>(at_ref.size());
  Vec3 worst{}, worst_any{};
  double norm = 0, norm_any = 0;
  bool any_inside = false;
  for (size_t i = 0; i < e.marks.size(); ++i) {
    StaticMark& m = e.marks[i];
    Vec3 d{};
    // mean error = mean smoothed - truth, so the displacement error is the difference of mean errors.
    for (int a = 0; a < 3; ++a) d[a] = m.mean_error_mm[a] - origin[a];
    m.ruler_error_mm = d;
    if (std::find(at_ref.begin(), at_ref.end(), i) != at_ref.end()) continue;
    for (int a = 0; a < 3; ++a) worst_any[a] = std::max(worst_any[a], std::abs(d[a]));
    norm_any = std::max(norm_any, std::hypot(d[0], d[1], d[2]));
    if (!m.face_inside) continue;
    any_inside = true;
    for (int a = 0; a < 3; ++a) worst[a] = std::max(worst[a], std::abs(d[a]));
    norm = std::max(norm, std::hypot(d[0], d[1], d[2]));
  }
  if (at_ref.size() == e.marks.size()) return;  // every mark at the origin: no displacement measured
  e.worst_precision_any_mm = worst_any;
  e.worst_precision_any_norm_mm = norm_any;
  if (!any_inside) return;
  e.worst_precision_mm = worst;
  e.worst_precision_norm_mm = norm;
}

}  // namespace

const char* to_string(Lock l) {
  switch (l) {
    case Lock::kCorrect:
      return "correct";
    case Lock::kWrongFace:
      return "wrong-face";
    case Lock::kNonFace:
      return "non-face";
    case Lock::kNotLocated:
      break;
  }
  return "not-located";
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double p95(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<size_t>(std::ceil(0.95 * static_cast<double>(v.size()) - 1e-9));
  return v[std::max<size_t>(rank, 1) - 1];
}

Evaluation evaluate(const Truth& truth, const std::vector<track::Pose>& poses, LabelLookup* labels,
                    const EvalConfig& config) {
  if (config.settle_frames < 0) throw std::invalid_argument("settle frames must be 0 or more");
  if (config.min_static_frames < 1)
    throw std::invalid_argument("the minimum static frames must be 1 or more");
  if (config.median_window < 1 || config.median_window % 2 == 0) {
    throw std::invalid_argument("the median window must be odd and positive");
  }
  Evaluation e;
  e.config = config;
  e.by_labels = labels != nullptr;
  e.rig = truth.rig;
  std::map<int64_t, const track::Pose*> by_frame;
  for (const track::Pose& p : poses) by_frame[p.frame_id] = &p;

  // Per frame: the target's row, the pose, the classification.
  std::vector<const TruthRow*> target;
  std::vector<const track::Pose*> pose;
  std::vector<int64_t> frame_ids;
  for (const auto& [frame, rows] : truth.frames) {
    const auto it = by_frame.find(frame);
    const track::Pose* p = it == by_frame.end() ? nullptr : it->second;
    const TruthRow* t = truth.person_row(frame, config.target);
    int on = -1;
    const Lock l = classify(p, rows, labels, config.target, on);
    e.per_frame_person.push_back(on);
    frame_ids.push_back(frame);
    target.push_back(t);
    pose.push_back(p);
    e.per_frame.push_back(l);
    ++e.frames;
    if (p == nullptr) ++e.frames_without_pose;
    const bool visible = t != nullptr && t->visible;
    if (l != Lock::kNotLocated) ++e.located;
    switch (l) {
      case Lock::kCorrect:
        ++e.correct;
        break;
      case Lock::kWrongFace:
        ++e.wrong_face;
        break;
      case Lock::kNonFace:
        ++e.non_face;
        break;
      case Lock::kNotLocated:
        ++e.not_located;
        break;
    }
    if (visible) {
      ++e.target_visible;
      if (l != Lock::kNotLocated) ++e.located_visible;
      if (l == Lock::kCorrect) ++e.correct_visible;
      if (!e.first_visible_frame) e.first_visible_frame = frame;
    }
    if (e.first_visible_frame && !e.first_lock_frame && l == Lock::kCorrect && t != nullptr) {
      e.first_lock_frame = frame;
      e.time_to_lock_frames = frame - *e.first_visible_frame;
      e.time_to_lock_s = t->time_s - truth.person_row(*e.first_visible_frame, config.target)->time_s;
    }
  }
  e.tracker_performance = ratio(e.correct_visible, e.target_visible);
  e.correct_lock_rate = ratio(e.correct_visible, e.located_visible);
  e.wrong_face_rate = ratio(e.wrong_face, e.frames);
  e.non_face_rate = ratio(e.non_face, e.frames);

  const size_t n = frame_ids.size();
  auto measured = [&](size_t i) {
    return e.per_frame[i] == Lock::kCorrect && pose[i]->valid && target[i] != nullptr;
  };
  auto error = [&](size_t i) {
    const Vec3 s = vec(pose[i]->smoothed_mm), t = vec(target[i]->position_mm);
    return Vec3{s[0] - t[0], s[1] - t[1], s[2] - t[2]};
  };

  // Static runs: consecutive truth frames with the same target position.
  std::vector<int> run_of(n, -1);  // static run index, -1 moving
  std::vector<std::pair<size_t, size_t>> runs;
  for (size_t i = 0; i < n;) {
    size_t j = i + 1;
    if (target[i] != nullptr) {
      while (j < n && target[j] != nullptr && frame_ids[j] == frame_ids[j - 1] + 1 &&
             same_position(*target[j], *target[i])) {
        ++j;
      }
    }
    if (j - i >= 2) {
      for (size_t k = i; k < j; ++k) run_of[k] = static_cast<int>(runs.size());
      runs.emplace_back(i, j);
    }
    i = j;
  }
  for (const auto& [a, b] : runs) {
    std::vector<size_t> m;
    for (size_t i = a + static_cast<size_t>(config.settle_frames); i < b; ++i) {
      if (measured(i)) m.push_back(i);
    }
    if (static_cast<int>(m.size()) < config.min_static_frames) continue;
    StaticMark mark;
    mark.first_frame = frame_ids[a];
    mark.last_frame = frame_ids[b - 1];
    mark.truth_mm = vec(target[a]->position_mm);
    mark.face_inside = face_inside(*target[a], truth.rig);
    mark.n = static_cast<int>(m.size());
    Vec3 mean{};
    for (size_t i : m) {
      const Vec3 s = vec(pose[i]->smoothed_mm);
      for (int k = 0; k < 3; ++k) mean[k] += s[k];
    }
    for (double& v : mean) v /= mark.n;
    for (int k = 0; k < 3; ++k) mark.mean_error_mm[k] = mean[k] - mark.truth_mm[k];
    for (size_t i : m) {
      const Vec3 s = vec(pose[i]->smoothed_mm);
      for (int k = 0; k < 3; ++k) mark.jitter_mm[k] = std::max(mark.jitter_mm[k], std::abs(s[k] - mean[k]));
    }
    e.marks.push_back(mark);
  }
  if (!e.marks.empty()) {
    Vec3 worst{}, jitter{};
    double norm = 0;
    for (const StaticMark& m : e.marks) {
      for (int k = 0; k < 3; ++k) {
        worst[k] = std::max(worst[k], std::abs(m.mean_error_mm[k]));
        jitter[k] = std::max(jitter[k], m.jitter_mm[k]);
      }
      norm = std::max(norm, std::hypot(m.mean_error_mm[0], m.mean_error_mm[1], m.mean_error_mm[2]));
    }
    e.worst_static_error_mm = worst;
    e.worst_static_jitter_mm = jitter;
    e.worst_static_error_norm_mm = norm;
  }
  ruler_precision(e);

  // Moving segments: maximal runs of consecutive frames in no static run.
  std::array<std::vector<double>, 3> dev;
  Vec3 step{};
  std::array<bool, 3> has_step{};
  for (size_t i = 0; i < n;) {
    if (run_of[i] >= 0) {
      ++i;
      continue;
    }
    size_t j = i + 1;
    while (j < n && run_of[j] < 0 && frame_ids[j] == frame_ids[j - 1] + 1) ++j;
    std::vector<size_t> m;
    for (size_t k = i; k < j; ++k) {
      if (measured(k)) m.push_back(k);
    }
    if (!m.empty()) ++e.moving_segments;
    const int half = config.median_window / 2;
    for (size_t q = 0; q < m.size(); ++q) {
      const size_t lo = q >= static_cast<size_t>(half) ? q - half : 0;
      const size_t hi = std::min(m.size(), q + half + 1);
      const Vec3 eq = error(m[q]);
      for (int a = 0; a < 3; ++a) {
        std::vector<double> w;
        for (size_t r = lo; r < hi; ++r) w.push_back(error(m[r])[a]);
        dev[a].push_back(std::abs(eq[a] - median(w)));
      }
      if (q > 0 && frame_ids[m[q]] == frame_ids[m[q - 1]] + 1) {
        const Vec3 s1 = vec(pose[m[q]]->smoothed_mm), s0 = vec(pose[m[q - 1]]->smoothed_mm);
        for (int a = 0; a < 3; ++a) {
          const double d = std::abs(s1[a] - s0[a]);
          if (d > 1e-9 && (!has_step[a] || d < step[a])) {
            step[a] = d;
            has_step[a] = true;
          }
        }
      }
    }
    i = j;
  }
  e.dynamic_n = static_cast<int>(dev[0].size());
  if (e.dynamic_n > 0) {
    Vec3 mx{}, p{};
    for (int a = 0; a < 3; ++a) {
      mx[a] = *std::max_element(dev[a].begin(), dev[a].end());
      p[a] = p95(dev[a]);
    }
    e.dynamic_max_mm = mx;
    e.dynamic_p95_mm = p;
  }
  if (has_step[0] || has_step[1] || has_step[2]) e.smallest_step_mm = step;

  // Depth error and the depths of the resolution.
  std::vector<double> z, dz, dz_raw;
  for (size_t i = 0; i < n; ++i) {
    if (!measured(i)) continue;
    const double tz = target[i]->position_mm.z;
    z.push_back(tz);
    dz.push_back(std::abs(pose[i]->smoothed_mm.z - tz));
    dz_raw.push_back(std::abs(pose[i]->raw_mm.z - tz));
  }
  e.depth.n = static_cast<int>(z.size());
  if (!z.empty()) {
    e.depth.median_mm = median(dz);
    e.depth.p95_mm = p95(dz);
    e.depth.raw_median_mm = median(dz_raw);
    e.depth.raw_p95_mm = p95(dz_raw);
    const double f = truth.rig.focal_px, b = truth.rig.baseline_mm;
    for (double d :
         {*std::min_element(z.begin(), z.end()), median(z), *std::max_element(z.begin(), z.end())}) {
      e.resolution.push_back({d, d / f, d * d / (b * f)});
    }
  }
  return e;
}

PositionError position_error(const Truth& truth, const std::vector<track::Pose>& poses, const Evaluation& e) {
  std::map<int64_t, const track::Pose*> by_frame;
  for (const auto& p : poses) by_frame[p.frame_id] = &p;
  std::vector<double> errors;
  size_t i = 0;
  for (const auto& [frame, rows] : truth.frames) {
    const Lock lock = i < e.per_frame.size() ? e.per_frame[i] : Lock::kNotLocated;
    ++i;
    const auto it = by_frame.find(frame);
    const TruthRow* t = truth.person_row(frame, e.config.target);
    if (lock != Lock::kCorrect || it == by_frame.end() || !it->second->valid || t == nullptr) continue;
    const cv::Point3d d = it->second->smoothed_mm - t->position_mm;
    errors.push_back(std::sqrt(d.dot(d)));
  }
  return {errors.empty() ? 0.0 : median(errors), static_cast<int>(errors.size())};
}

std::vector<UserEvaluation> evaluate_users(const Truth& truth, const PoseFile& poses, LabelLookup* labels,
                                           const EvalConfig& config) {
  // Every name the truth gives a person.
  std::map<std::string, int> person_of;
  for (const auto& [frame, rows] : truth.frames)
    for (const TruthRow& r : rows) person_of.emplace(r.name, r.person);
  std::vector<UserEvaluation> out;
  std::set<int> persons;
  for (const std::string& user : poses.users) {
    const auto it = person_of.find(user);
    if (it == person_of.end())
      throw io::InputError(
          fmt::format("'{}': user '{}' is no person of '{}' (a scene names its people: "
                      "name: {})",
                      poses.file, user, truth.file, user));
    persons.insert(it->second);
    out.push_back({user, it->second, {}, 0});
  }
  for (size_t u = 0; u < out.size(); ++u) {
    std::vector<track::Pose> mine;
    for (const track::Pose& p : poses.poses)
      if (p.user == static_cast<int>(u)) mine.push_back(p);
    EvalConfig c = config;
    c.target = out[u].person;
    out[u].eval = evaluate(truth, mine, labels, c);
    for (int on : out[u].eval.per_frame_person)
      out[u].swapped += on > 0 && on != out[u].person && persons.count(on) > 0;
  }
  return out;
}

}  // namespace headtrack::eval
