#include "trials/lock_grid.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>

#include "pyramid/pyramid.hpp"
#include "scan/background_test.hpp"
#include "scan/recognition_scan.hpp"
#include "sim/hard_scenes.hpp"
#include "sim/rig.hpp"
#include "sim/scene.hpp"
#include "sim/sensor.hpp"
#include "trials/recognition_protocol.hpp"

namespace headtrack::eval {

const char* to_string(LockMiss m) {
  switch (m) {
    case LockMiss::kRejected:
      return "the scan found the user under the threshold, the lock was refused";
    case LockMiss::kSearch:
      return "the scan missed the user's basin";
    case LockMiss::kThreshold:
      return "the user's best window over the threshold";
    case LockMiss::kRecognizer:
      return "another window scores better at the user's level";
    case LockMiss::kWrong:
      return "locked off the user";
  }
  return "?";
}

void GridCount::add(const GridCount& o) {
  positions += o.positions;
  within += o.within;
  later += o.later;
  never += o.never;
  wrong += o.wrong;
  for (const auto& [k, v] : o.misses) misses[k] += v;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// Where both cameras see the face box whole (rolled by up to `roll_deg`, 2 px to spare) at depth z, in
// the rig's mm: x0..x1, y0..y1 (x1 < x0 when nowhere).
struct ViewBox {
  double x0, x1, y0, y1;
  bool empty() const { return x1 < x0 || y1 < y0; }
};

ViewBox shared_view(const sim::Rig& rig, cv::Size window, double train_depth, double z, double roll_deg) {
  const double scale = train_depth / z;
  const double c = std::cos(roll_deg * kPi / 180), n = std::sin(roll_deg * kPi / 180);
  const double fw = window.width * scale, fh = window.height * scale;
  const double bw = c * fw + n * fh, bh = n * fw + c * fh;
  const double disp = rig.disparity(z);
  const cv::Size img = rig.size();
  const double u0 = bw / 2 + 2 + disp, u1 = img.width - 1 - bw / 2 - 2;
  const double v0 = bh / 2 + 2, v1 = img.height - 1 - bh / 2 - 2;
  const auto mm_x = [&](double u) { return (u - rig.cx()) * z / rig.focal_px(); };
  const auto mm_y = [&](double v) { return (v - rig.cy()) * z / rig.focal_px(); };
  return {mm_x(u0), mm_x(u1), mm_y(v0), mm_y(v1)};
}

// The user's face box out of both images (none of it in view).
bool wholly_out(const sim::HardScene& s) {
  const double r = s.roll_deg * kPi / 180, c = std::abs(std::cos(r)), n = std::abs(std::sin(r));
  const double bw = (c * s.window.width + n * s.window.height) * s.scale;
  for (const cv::Point2d& q : s.truth) {
    if (q.x + bw / 2 >= -0.5 && q.x - bw / 2 <= s.image.width - 0.5) return false;
  }
  return true;
}

class PersonTrial {
 public:
  PersonTrial(sim::HardSceneMaker& maker, uint64_t seed, const sim::HardSceneRequest& req,
              const sim::HardScene& first, const LockGridOptions& o, const kernels::Table& kernels)
      : maker_(maker),
        seed_(seed),
        req_(req),
        o_(o),
        kernels_(kernels),
        user_(scene_user(first, 1, track::BankSplit::kNone, seed, kernels)),
        tracker_(user_.profile, o.tracker, user_.q, first.image, user_.background, kernels),
        front_(first.image, std::nullopt, std::nullopt) {
    req_.training = false;
    // The diagnosis's background tests, as the tracker builds them.
    if (o.tracker.background_test && o.tracker.background_search) {
      for (size_t cam = 0; cam < 2; ++cam) {
        track::ImagePyramid bp;
        front_.process(cam == 0 ? user_.background.left : user_.background.right, bp);
        for (size_t l = 0; l < track::kLevels; ++l) {
          backgrounds_[cam][l] = std::make_unique<scan::BackgroundTest>(
              bp.level[l].clone(), first.window.width, first.window.height, kernels);
        }
      }
    }
  }

  sim::HardScene scene(const cv::Vec3d& at, int64_t layout, sim::HardSceneRequest req) {
    req.user_mm = at;
    req.layout = layout;
    return maker_.make(seed_, noise_frame_++, req);
  }

  track::Pose process(const sim::HardScene& s) {
    front_.process(s.frame[0], left_);
    front_.process(s.frame[1], right_);
    return tracker_.process(frame_id_++, left_, right_);
  }

  // One position of a grid: frames of the static scene until a lock on the user (or max_frames).
  void position(const cv::Vec3d& at, int64_t layout, GridCount& count, PersonLocks& person,
                const char* grid) {
    tracker_.reset();
    ++count.positions;
    int locked = 0;
    bool wrong = false;
    std::string wrong_line;
    std::optional<sim::HardScene> first;
    for (int f = 0; f < o_.max_frames && locked == 0; ++f) {
      sim::HardScene s = scene(at, layout, req_);
      const track::Pose pose = process(s);
      if (on_user(s, pose)) {
        locked = f + 1;
      } else if (pose.located) {
        if (!wrong) {
          wrong_line = fmt::format(
              "{} {} {}x{} {} grid at ({:.0f}, {:.0f}, {:.0f}) mm: frame {} locked off the user, {} "
              "({:.0f},{:.0f}) at {:.2f} % (the user at ({:.0f},{:.0f}))",
              s.identity, s.background, s.window.width, s.window.height, grid, at[0], at[1], at[2], f + 1,
              pose.side == Side::kRight ? "right" : "left", pose.centre.x, pose.centre.y, pose.confidence,
              s.truth[pose.side == Side::kRight ? 1 : 0].x, s.truth[pose.side == Side::kRight ? 1 : 0].y);
        }
        wrong = true;
        tracker_.reset();  // locked on someone else: the next frame recognizes again
      }
      if (f == 0) first = std::move(s);
    }
    count.wrong += wrong;
    if (wrong) person.wrong_lines.push_back(wrong_line);
    if (locked > 0 && locked <= o_.lock_frames) {
      ++count.within;
      return;
    }
    ++(locked > 0 ? count.later : count.never);
    if (!o_.diagnose) return;
    auto [cause, line] = diagnose(*first);
    if (wrong && locked == 0) cause = LockMiss::kWrong;
    ++count.misses[cause];
    person.miss_lines.push_back(fmt::format(
        "{} {} {}x{} {}x{} {} grid at ({:.0f}, {:.0f}, {:.0f}) mm, roll {:.1f} deg, {} others: {}; {}",
        first->identity, first->background, first->window.width, first->window.height, first->image.width,
        first->image.height, grid, at[0], at[1], at[2], first->roll_deg, first->others,
        locked > 0 ? fmt::format("locked at frame {}", locked)
                   : fmt::format("never in {} frames", o_.max_frames),
        line));
  }

  // A walk out of view and back: the delay from fully back to the lock.
  RelockRun relock(int run) {
    RelockRun out;
    tracker_.reset();
    sim::HardSceneRequest req = req_;
    req.min_others = req.max_others = 1;
    req.others_off_rows = true;
    const int64_t layout = 5000 + run;
    const cv::Vec3d home = first_home_;
    const double dir = run % 2 == 0 ? -1.0 : 1.0;
    cv::Vec3d at = home;
    // One frame with the user at p: the scene, and whether the tracker located the user.
    const auto step = [&](const cv::Vec3d& p) {
      sim::HardScene s = scene(p, layout, req);
      const track::Pose pose = process(s);
      const bool user = on_user(s, pose);
      if (pose.located && !user) ++out.wrong;
      return std::make_pair(std::move(s), user);
    };
    for (int f = 0; f < 4 && !out.locked_at_start; ++f) out.locked_at_start = step(at).second;
    // Out: until no part of the face is in either image, then frames_out frames there.
    for (int f = 0; f < 1000; ++f) {
      at[0] += dir * o_.walk_mm;
      if (wholly_out(step(at).first)) break;
    }
    for (int f = 0; f < o_.frames_out; ++f) step(at);
    // Back, then standing at home.
    int since_back = -1;
    for (int f = 0; f < 2000; ++f) {
      if ((at[0] - home[0]) * dir > 0)
        at[0] = dir > 0 ? std::max(home[0], at[0] - o_.walk_mm) : std::min(home[0], at[0] + o_.walk_mm);
      const auto [s, user] = step(at);
      if (since_back < 0 && s.user_whole) since_back = 0;
      if (since_back < 0) continue;
      if (user) {
        out.delay = since_back;
        break;
      }
      if (++since_back > o_.relock_wait) break;
    }
    return out;
  }

  void set_home(const cv::Vec3d& h) { first_home_ = h; }

 private:
  // Per camera: the user's best window (the exhaustive scan over the windows within half the face of
  // the user's true centre, at every level) against what the tracker's scan found at that level.
  std::pair<LockMiss, std::string> diagnose(const sim::HardScene& s) {
    const int w = s.window.width, h = s.window.height;
    const pyramid::Pyramid& pyr = front_.pyramid();
    track::ImagePyramid lp, rp;
    front_.process(s.frame[0], lp);
    front_.process(s.frame[1], rp);
    const double thr = o_.tracker.recognition_threshold;
    LockMiss cause = LockMiss::kThreshold;
    double best_user = 1e9;
    std::string line;
    scan::ExhaustiveScan exhaustive(w, h, kernels_);
    scan::RecognitionParams params;  // as the tracker scans after a reset (no last place)
    params.threshold_percent = thr;
    for (size_t cam = 0; cam < 2; ++cam) {
      const track::ImagePyramid& p = cam == 0 ? lp : rp;
      const net::SomBank& bank = (cam == 0 ? user_.profile.left : user_.profile.right).recognizer;
      scan::ScanResult user, seeded;
      int user_level = -1;
      for (size_t l = 0; l < track::kLevels; ++l) {
        const cv::Mat& img = p.level[l];
        if (img.cols < w || img.rows < h) continue;
        const cv::Point2d t = pyr.from_base(s.truth[cam], static_cast<int>(l));
        const cv::Point2d sc = pyr.scale(static_cast<int>(l));
        const int rx = static_cast<int>(w * s.scale / 2 / sc.x),
                  ry = static_cast<int>(h * s.scale / 2 / sc.y);
        const cv::Rect roi =
            cv::Rect(static_cast<int>(std::lround(t.x)) - rx - w / 2,
                     static_cast<int>(std::lround(t.y)) - ry - h / 2, 2 * rx + w, 2 * ry + h) &
            cv::Rect(0, 0, img.cols, img.rows);
        if (roi.width < w || roi.height < h) continue;
        scan::ScanResult r = exhaustive.scan(img(roi), bank);
        r.position += roi.tl();
        if (user_level < 0 || r.sad < user.sad) {
          user = r;
          user_level = static_cast<int>(l);
        }
      }
      if (user_level < 0) {
        line +=
            fmt::format("{}{}: the user is not in view", cam == 0 ? "" : "; ", cam == 0 ? "left" : "right");
        continue;
      }
      const cv::Mat& img = p.level[static_cast<size_t>(user_level)];
      params.background = backgrounds_[cam][static_cast<size_t>(user_level)].get();
      scan::RecognitionScan rs(w, h, img.size(), kernels_);
      seeded = rs.scan(img, bank, params);
      const bool seeded_user = std::abs(seeded.position.x - user.position.x) <= 1 &&
                               std::abs(seeded.position.y - user.position.y) <= 1;
      LockMiss c = LockMiss::kThreshold;
      if (user.confidence <= thr) {
        c = seeded_user ? LockMiss::kRejected
                        : (seeded.sad < user.sad ? LockMiss::kRecognizer : LockMiss::kSearch);
      }
      if (user.confidence < best_user) {
        best_user = user.confidence;
        cause = c;
      }
      line += fmt::format(
          "{}{}: the user's best level {} ({},{}) {:.2f} %, the scan's at that level ({},{}) {:.2f} %",
          cam == 0 ? "" : "; ", cam == 0 ? "left" : "right", user_level, user.position.x, user.position.y,
          user.confidence, seeded.position.x, seeded.position.y, seeded.confidence);
    }
    return {cause, fmt::format("{}: {}", to_string(cause), line)};
  }

  sim::HardSceneMaker& maker_;
  uint64_t seed_;
  sim::HardSceneRequest req_;
  const LockGridOptions& o_;
  const kernels::Table& kernels_;
  SceneUser user_;
  track::Tracker tracker_;
  track::CameraFrontEnd front_;
  track::ImagePyramid left_, right_;
  std::array<std::array<std::unique_ptr<scan::BackgroundTest>, track::kLevels>, 2> backgrounds_;
  int64_t frame_id_ = 0;
  uint64_t noise_frame_ = 1;
  cv::Vec3d first_home_;
};

std::string count_row(const std::string& name, const GridCount& c) {
  const double n = std::max(1, c.positions);
  const auto share = [&](int k) { return fmt::format("{} ({:.1f} %)", k, 100.0 * k / n); };
  std::string causes;
  for (const auto& [k, v] : c.misses) {
    causes += fmt::format("{}{}: {}", causes.empty() ? "" : "; ", to_string(k), v);
  }
  return fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", name, c.positions, share(c.within),
                     share(c.later), share(c.never), c.wrong, causes.empty() ? "-" : causes);
}

}  // namespace

LockGridResult run_lock_grid(const sim::FaceSets& sets, const std::filesystem::path& data,
                             const std::vector<int>& people, const LockGridOptions& options,
                             const kernels::Table& kernels) {
  sim::HardSceneMaker maker(sets, data);
  LockGridResult result;
  result.options = options;
  const double max_scale = sim::HardSceneOptions{}.max_scale;
  const double max_roll = sim::HardSceneOptions{}.max_roll_deg;
  for (const int person : people) {
    const uint64_t seed = sim::mix_seed(options.seed, static_cast<uint64_t>(person));
    sim::HardSceneRequest req =
        person_request(person, options.min_others, options.max_others, options.vga_share);
    const sim::HardScene first = maker.make(seed, 0, req);
    PersonTrial trial(maker, seed, req, first, options, kernels);
    trial.set_home(first.home_mm);
    PersonLocks p;
    p.identity = first.identity;
    p.set = first.set;
    p.window = first.window;
    p.image = first.image;
    sim::RigConfig rc;
    rc.size = first.image;
    const sim::Rig rig(rc);
    const double zt = first.train_depth_mm;
    const auto view = [&](double z) { return shared_view(rig, first.window, zt, z, max_roll); };
    if (options.fine) {
      // The points: the sweet spot at the trained size and at 1.2x, a quarter of the shared view in from
      // its top-left corner at 1x and from its bottom-right corner at 1.1x.
      std::vector<cv::Vec3d> points{first.home_mm, {first.home_mm[0], first.home_mm[1], zt / 1.2}};
      const ViewBox v1 = view(zt), v11 = view(zt / 1.1);
      if (!v1.empty()) points.push_back({v1.x0 + 0.25 * (v1.x1 - v1.x0), v1.y0 + 0.25 * (v1.y1 - v1.y0), zt});
      if (!v11.empty())
        points.push_back({v11.x0 + 0.75 * (v11.x1 - v11.x0), v11.y0 + 0.75 * (v11.y1 - v11.y0), zt / 1.1});
      const int k = static_cast<int>(std::lround(options.fine_reach_mm / options.fine_step_mm));
      for (size_t i = 0; i < points.size() && static_cast<int>(i) < options.fine_points; ++i) {
        for (int dy = -k; dy <= k; ++dy) {
          for (int dx = -k; dx <= k; ++dx) {
            const cv::Vec3d at =
                points[i] + cv::Vec3d(dx * options.fine_step_mm, dy * options.fine_step_mm, 0);
            trial.position(at, static_cast<int64_t>(i), p.fine, p, "fine");
          }
        }
      }
    }
    if (options.coarse) {
      int64_t layout = 1000;
      int depths = 0;
      for (double z = zt; zt / z <= max_scale + 1e-9; z -= options.coarse_step_mm) {
        if (options.coarse_depths > 0 && depths++ == options.coarse_depths) break;
        const ViewBox v = view(z);
        if (v.empty()) continue;
        const double s = options.coarse_step_mm, hx = first.home_mm[0];
        for (double y = std::ceil(v.y0 / s) * s; y <= v.y1; y += s) {
          for (double x = hx + std::ceil((v.x0 - hx) / s) * s; x <= v.x1; x += s) {
            trial.position({x, y, z}, layout++, p.coarse, p, "coarse");
          }
        }
      }
    }
    if (options.relock) {
      for (int r = 0; r < options.relock_runs; ++r) p.relock.push_back(trial.relock(r));
    }
    result.people.push_back(std::move(p));
  }
  return result;
}

std::string lock_grid_tables(const LockGridResult& result, size_t max_miss_lines) {
  const LockGridOptions& o = result.options;
  std::map<std::string, GridCount> fine, coarse;
  GridCount fine_all, coarse_all;
  struct Relock {
    int runs = 0, start = 0, within = 0, never = 0, wrong = 0;
    std::vector<int> delays;
  };
  std::map<std::string, Relock> relock;
  Relock relock_all;
  for (const PersonLocks& p : result.people) {
    const std::string image = fmt::format("{}x{} images", p.image.width, p.image.height);
    for (const std::string& k : {p.set, image}) {
      fine[k].add(p.fine);
      coarse[k].add(p.coarse);
    }
    fine_all.add(p.fine);
    coarse_all.add(p.coarse);
    for (const RelockRun& r : p.relock) {
      for (Relock* x : {&relock[p.set], &relock_all}) {
        ++x->runs;
        x->start += r.locked_at_start;
        x->within += r.delay >= 0 && r.delay < o.lock_frames;
        x->never += r.delay < 0;
        x->wrong += r.wrong;
        if (r.delay >= 0) x->delays.push_back(r.delay);
      }
    }
  }
  const std::string head = fmt::format(
      "| positions of | positions | locked within {} frames | later (within {}) | never (in {}) | positions "
      "with a wrong lock | not within {} frames: why (first frame) |\n|---|---:|---:|---:|---:|---:|---|\n",
      o.lock_frames, o.max_frames, o.max_frames, o.lock_frames);
  std::string t;
  if (o.fine) {
    t += fmt::format("**Fine grid: {:.0f} mm steps over +-{:.0f} mm around {} points a person**\n\n",
                     o.fine_step_mm, o.fine_reach_mm, o.fine_points);
    t += head;
    for (const auto& [k, c] : fine) t += count_row(k, c);
    t += count_row("all", fine_all) + "\n";
  }
  if (o.coarse) {
    t += fmt::format(
        "**Coarse grid: {:.0f} mm steps over the shared view, faces 1-1.44x the trained size**\n\n",
        o.coarse_step_mm);
    t += head;
    for (const auto& [k, c] : coarse) t += count_row(k, c);
    t += count_row("all", coarse_all) + "\n";
  }
  if (o.relock) {
    t += fmt::format(
        "**Re-lock: out of both views at {:.0f} mm a frame, {} frames out, back; one other person in "
        "view**\n\n"
        "| runs of | runs | locked at the start | re-locked within {} frames of fully back | delays (frames "
        "after fully back; 0: that frame) | never (in {} frames) | frames locked off the user |\n"
        "|---|---:|---:|---:|---|---:|---:|\n",
        o.walk_mm, o.frames_out, o.lock_frames, o.relock_wait);
    const auto row = [&](const std::string& name, Relock r) {
      std::sort(r.delays.begin(), r.delays.end());
      std::string d;
      for (const int x : r.delays) d += fmt::format("{}{}", d.empty() ? "" : " ", x);
      t += fmt::format("| {} | {} | {} | {} ({:.1f} %) | {} | {} | {} |\n", name, r.runs, r.start, r.within,
                       100.0 * r.within / std::max(1, r.runs), d.empty() ? "-" : d, r.never, r.wrong);
    };
    for (const auto& [k, r] : relock) row(k, r);
    row("all", relock_all);
    t += "\n";
  }
  size_t nw = 0, total_wrong = 0;
  for (const PersonLocks& p : result.people) total_wrong += p.wrong_lines.size();
  if (total_wrong > 0) {
    t += fmt::format("Positions with a lock off the user ({}{}):\n\n", total_wrong,
                     total_wrong > max_miss_lines ? fmt::format(", the first {}", max_miss_lines) : "");
    for (const PersonLocks& p : result.people) {
      for (const std::string& m : p.wrong_lines) {
        if (nw++ < max_miss_lines) t += "- " + m + "\n";
      }
    }
    t += "\n";
  }
  size_t n = 0, total = 0;
  for (const PersonLocks& p : result.people) total += p.miss_lines.size();
  if (total > 0) {
    t += fmt::format("Positions not locked within {} frames ({}{}):\n\n", o.lock_frames, total,
                     total > max_miss_lines ? fmt::format(", the first {}", max_miss_lines) : "");
    for (const PersonLocks& p : result.people) {
      for (const std::string& m : p.miss_lines) {
        if (n++ < max_miss_lines) t += "- " + m + "\n";
      }
    }
    t += "\n";
  }
  return t;
}

}  // namespace headtrack::eval
