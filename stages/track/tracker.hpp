// The tracker of thesis chapter 5, one frame at a time, on the front end's pyramids (front_end.hpp).
// It owns the mode, the prediction and the smoothing state: the one loop of the graph.
//
// RECOGNIZE (5.2 (4)-(7)): each side's recognizer scans every pyramid level with the recognition scan
//   (scan/recognition_scan.hpp; it also descends from where the face was last seen, when it was); a side's
//   best window counts only at or under the recognition threshold and, with a background snapshot, only if it
//   is closer to the recognizer than to the background at the same place (the background test). Arbitration:
//   the side with the better (lower) confidence is tracked; with neither, recognition goes on next frame. The
//   scans of each (side, level) touch separate state: a frame's six scans are independent tasks, run by the
//   tracker's TaskRunner (in order by default; the engine runs them on its threads), then combined in level
//   order, so the result does not depend on how they ran.
// TRACK (5.2 (8)-(10)): the detector every w/10, h/10 in the 2w x 2h window around the predicted
//   position on the tracked side and level, then the tracking net pixel by pixel within +-w/10, +-h/10
//   (each step's windows in two parts, tasks of the same TaskRunner: scan/window_search.hpp);
//   above the detection threshold the track is lost and the same frame is recognized again (both sides,
//   through the same TaskRunner; recognize_on_loss, the thesis waits for the next frame). The prediction
//   is next = current + (current - previous).
// Then (5.2 (11), (12)): the face window, scaled to level 0, is matched in the other image along the
//   same rows (around the predicted disparity while tracking), triangulated through Q, and smoothed by
//   the median of the last four positions.
// Several users (the user database, thesis 7.2; `track --user all` or a list): every user's recognizer
//   scans both sides (their scans are tasks of the same TaskRunner), and a lock names the user whose best
//   side matches best relative to how well that user's recognizer matches the other users' faces (its
//   confidence over its median confidence on their recognizer vectors), only at or under both the
//   recognition threshold and the identification ratio (measured on untrained faces: bench/RESULTS.md,
//   "The user database"); that user's detector and tracker follow the
//   face until it is lost, and every lock (after a loss too) compares all users again. With one user
//   the tracker is the thesis's, frame for frame.
// Several recognizer banks per side (profile.hpp, `train --banks K`; thesis 7.2): every bank of a user
//   scans both sides (more tasks of the same TaskRunner), a user's side candidate is the best window of
//   all its banks by SAD (the banks share the face window size, so SADs compare; a bank's window counts
//   only at or under the recognition threshold and past the background test, as one bank's does),
//   arbitration picks the side as before, and the winning bank's detector and tracker follow the face
//   until it is lost. With one bank a user the tracker is as before, frame for frame.
// Several users at once (set_max_users(N), `track --max-users N`; issue 17 item 2): up to N tracks, each
//   with its own mode, side, level, predicted window, stereo match, disparity prediction and median
//   smoothing, each lost and re-found on its own. A frame first runs the TRACK step of every track (in
//   track order), then their stereo; two tracks whose level-0 windows (in the left image: a right-side
//   window moved by its disparity) overlap by more than half the smaller one are on one face: the track
//   whose own recognizer (its user's locking bank, at its window) matches better relative to that bank's
//   confidence on the other users' faces (impostor_level) keeps it, the other is lost (a crossing: the
//   face in front wins, the one behind is found again when it shows). Then, while a track is free, the
//   users not being tracked are recognized on copies of the frame's levels in which every tracked face
//   window (grown by a fifth; in the other image at its disparity, or over the whole disparity range
//   before there is one) is filled flat with its mean, and a window that still overlaps a tracked one
//   by more than a quarter is no candidate: one person is never tracked twice. The lock is the user
//   database's rule over those users; one lock a frame, into the first free track. While a track is
//   free recognition runs every frame (the cost of looking for the next user). With N = 1 (the
//   default) this is the one-track tracker above, frame for frame.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "base/vocabulary.hpp"
#include "headtrack/kernels/kernels.hpp"
#include "prediction/linear_predictor.hpp"
#include "scan/background_test.hpp"
#include "scan/recognition_scan.hpp"
#include "scan/window_search.hpp"
#include "smoothing/median_filter.hpp"
#include "stereo/stereo_matcher.hpp"
#include "stereo/triangulation.hpp"
#include "track/arbitration.hpp"
#include "track/front_end.hpp"
#include "track/profile.hpp"

namespace headtrack::track {

using headtrack::Mode;  // base/vocabulary.hpp
using headtrack::Side;

// Thresholds in the thesis's units: confidence percent, 0 % a perfect match (5.2 (3)).
struct TrackerConfig {
  double recognition_threshold = 9.0;  // a recognizer window at or under it is the user
  double detection_threshold = 10.0;   // a detector window over it loses the track
  bool background_test = true;         // when a background snapshot exists
  // With the background test: the recognition scan drops the candidates the test refuses before it picks
  // where to descend (RecognitionParams::background); false: only the scan's one answer is tested. Off
  // by default: it locks users the scan's answer hid (bench/RESULTS.md, bench_lock), but also faces cut
  // by the image border beside their centre (tests/e2e DummyRulerXyz: 9 such frames of 190).
  bool background_search = false;
  bool recognize_on_loss = true;  // a frame that loses the track is recognized again at once
  double min_depth_mm = 600;      // the stereo search range, as depths
  double max_depth_mm = 4000;
  int disparity_margin = 8;  // +- pixels around the predicted disparity while tracking
  int smoothing_window = 4;  // the median of the last four
  // While tracking, the front end computes only what the tracker will read of the next frame
  // (Tracker::plan; issue 19); false: every frame in full. The same poses either way.
  bool window_front_end = true;
  // With several users: a lock names the user with the lowest ratio of their recognizer's confidence to
  // its confidence on the other users' faces (Tracker::impostor_level), only at or under this ratio.
  double identification_ratio = 0.65;
};

// One field of the config file, for its documentation (`headtrack config`, README "Tracker config"):
// name, what it does, the range a value must lie in, and whether it is a number, a whole number or
// on/off.
struct TrackerConfigField {
  enum class Kind { real, integer, boolean };
  const char* name;
  Kind kind;
  double lo, hi;  // the accepted range (booleans 0..1)
  const char* unit;
  const char* help;
  double value(const TrackerConfig& c) const;  // this field's value in `c`
};
// Every field, in the order of the file.
std::span<const TrackerConfigField> tracker_config_fields();

// A config file (YAML, with or without OpenCV's "%YAML:1.0" line) with the fields above; missing fields
// keep their defaults, booleans are true/false or 1/0, unknown fields and out-of-range values are errors
// naming the file and the field.
TrackerConfig load_tracker_config(const std::filesystem::path& file);
// The config as a YAML file to edit: every field with its value, and a comment with what it does, its
// range and its default (the text `headtrack config defaults` prints; load_tracker_config reads it).
std::string tracker_config_yaml(const TrackerConfig& config);
// tracker_config_yaml, written to a temporary file and renamed into place.
void save_tracker_config(const TrackerConfig& config, const std::filesystem::path& file);

struct Pose {
  int64_t frame_id = 0;
  Mode mode = Mode::kRecognize;  // the mode this frame was processed in
  Side side = Side::kNone;       // the tracked side, kNone when the face was not found
  bool located = false;          // the face was found in the tracked image
  bool valid = false;            // and a 3D position came out of the stereo match
  cv::Point3d raw_mm{0, 0, 0};   // this frame's triangulated face centre (rectified left camera frame)
  cv::Point3d smoothed_mm{0, 0, 0};
  double confidence = 100.0;   // the tracker (or, at lock, the recognizer) confidence, percent
  cv::Point2d centre{-1, -1};  // face window centre in the tracked image, level-0 pixels
  cv::Size window;             // the face window at level 0
  int level = -1;
  double disparity = 0;
  stereo::Reject stereo = stereo::Reject::None;
  uint64_t evaluations = 0;  // network windows scored this frame
  // The tracked user: an index into the tracker's users (Tracker::user_profile), -1 when not located.
  int user = -1;
  // The user's recognizer bank that locked (profile.hpp, several banks), -1 when not located.
  int bank = -1;
  // With several users, on a frame that recognized: the best user's identification ratio (0 otherwise).
  double identification = 0;
  // The position predicted ahead of this frame's camera time (prediction/pose_predictor.hpp), set by
  // the output stage when the session predicts; `predicted` says it is there.
  bool predicted = false;
  cv::Point3d predicted_mm{0, 0, 0};
};

// Runs task(0) to task(n - 1) and returns when every one has finished; they may run at the same time
// and in any order. The tracker's default runs them in order on the calling thread.
using TaskRunner = std::function<void(int n, const std::function<void(int)>& task)>;

// A recognizer given to the tracker in place of its own (the SOM recognizers of 5.2 (4)-(6)), e.g. the
// LAMSTAR detector of chapter 6 (lamstar_recognizer.hpp): each side's best window of one frame over
// every level, at or under its own threshold (`found`). The arbitration compares the sides' `sad`
// (lower is better: any ordering key of the recognizer's), and `confidence` (percent, 0 perfect) is
// reported at the lock. `run` runs independent tasks (the engine's threads, or in order).
class Recognizer {
 public:
  virtual ~Recognizer() = default;
  virtual void recognize(const ImagePyramid& left, const ImagePyramid& right, const TaskRunner& run,
                         SideCandidate& l, SideCandidate& r) = 0;
};

class Tracker {
 public:
  // q: the rectification's disparity-to-depth matrix. image: the level-0 size of both cameras.
  Tracker(const Profile& profile, const TrackerConfig& config, const cv::Mat& q, cv::Size image,
          const std::optional<Background>& background = std::nullopt,
          const kernels::Table& kernels = kernels::active());
  // The user database: every profile in `users` (at least one, all of the same rig; the tracker keeps
  // the pointers), in the order a Pose's `user` counts them.
  Tracker(std::vector<const Profile*> users, const TrackerConfig& config, const cv::Mat& q, cv::Size image,
          const std::optional<Background>& background = std::nullopt,
          const kernels::Table& kernels = kernels::active());
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  Mode mode() const { return tracks_.front().mode; }  // the first track's
  const TrackerConfig& config() const { return config_; }
  int user_count() const;
  const Profile& user_profile(int user) const;
  // With several users: the median confidence of `user`'s recognizer (camera `s`, bank `bank`) on the
  // other users' recognizer vectors (all their banks), percent (0 with one user).
  double impostor_level(int user, Side s, int bank = 0) const;
  // The recognizer banks of `user` (profile.hpp).
  int bank_count(int user) const;

  // Who runs a frame's recognition scans and the parts of a tracking frame's search (see TaskRunner);
  // an empty one restores the default.
  void set_task_runner(TaskRunner run);
  // Recognition by `r` instead of the profile's SOM recognizers (null: back to those).
  void set_recognizer(std::unique_ptr<Recognizer> r);

  // One frame: recognition of both sides in RECOGNIZE mode, the search in TRACK mode, then stereo.
  // With max_users() > 1: the first track's pose (process(..., poses) gives every track's).
  Pose process(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right);
  // One frame, every track's pose (max_users() of them, in track order; a free track's is not located).
  // With one track, poses = {process(frame_id, left, right)}.
  void process(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right,
               std::vector<Pose>& poses);

  // How many users are tracked at once (1 by default). Throws std::invalid_argument unless
  // 1 <= n <= user_count(), or n > 1 with a recognizer of its own (set_recognizer). Resets the tracks.
  void set_max_users(int n);
  int max_users() const { return static_cast<int>(tracks_.size()); }

  // Forgets the track (mode back to RECOGNIZE) and where the face was last seen.
  void reset();

  // Recognition apart from the frames (issue 13 item 5; the engine's live runs, one track): a frame
  // that needs recognition is recognized on its own copy, beside the frames that follow, and a later
  // frame adopts the lock and is tracked from it, so a recognition frame holds up no frame behind it.
  //   set_defer_recognition(true): process() never recognizes; a frame in RECOGNIZE mode, or one
  //     that loses the track, comes back not located (mode as it was processed), the tracker in RECOGNIZE.
  //   recognize_lock(): the recognition of process() in RECOGNIZE mode (both sides, every level, the
  //     background test, arbitration, with several users identification), as a Lock, touching no
  //     track: it may run on another thread while this tracker goes on with process() (deferred),
  //     plan() and adopt() of other frames, one recognize_lock at a time.
  //   adopt(): the lock's window on a later frame: TRACK mode with the lock's position as the
  //     prediction (as the frame after a recognition frame is tracked in process()), the TRACK step
  //     and stereo on this frame; not located when the face is no longer there (RECOGNIZE again).
  // With defer off (the default) none of this is used and process() is the thesis's, frame for frame.
  struct Lock {
    int64_t frame_id = -1;  // the frame recognized
    bool found = false;     // a side passed arbitration (and, with several users, identification)
    int user = 0;
    int bank = 0;
    Side side = Side::kNone;
    int level = -1;
    cv::Point position{-1, -1};  // the face window centre at `level`
    double confidence = 100.0;   // the recognizer's, percent
    double identification = 0;   // with several users: the best user's identification ratio
    uint64_t evaluations = 0;    // windows scored
  };
  // Where recognition descends from (the last located face), read between frames for recognize_lock.
  struct Hint {
    Side side = Side::kNone;
    cv::Point2d seen{-1, -1};  // level 0
  };
  Hint recognition_hint() const;
  // Throws std::invalid_argument with max_users() > 1 (several tracks recognize masked frames).
  void set_defer_recognition(bool on);
  bool defers_recognition() const { return defer_; }
  // `run` runs this recognition's scans (empty: in order on the calling thread; not the task runner of
  // set_task_runner, so it never waits for the threads the frames need).
  Lock recognize_lock(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right, const Hint& hint,
                      const TaskRunner& run = {});
  Pose adopt(int64_t frame_id, const Lock& lock, const ImagePyramid& left, const ImagePyramid& right);

  // What this tracker will read of frame `frame_id` (after the last frame it processed), for the
  // window-only front end: while tracking, the detector's and tracker's search around the position
  // predicted for that frame on the tracked side and level, its level-0 face windows, and the stereo
  // partner band in the other image (around the predicted disparity, or the whole depth range before
  // there is one). None: read everything (recognition, window_front_end off, or no frame yet).
  // Whatever the plan misses (a loss recognized in the same frame, a match outside the band) the
  // tracker requires from the frame itself (ImagePyramid::require), so the poses do not depend on it.
  // Reads the tracker's state: call it between frames, not during process().
  struct FramePlan {
    LevelAreas left, right;
  };
  std::optional<FramePlan> plan(int64_t frame_id) const;

 private:
  struct SideState;
  struct Bank;
  struct User;
  // One track's state (one user followed): the mode, the prediction and the smoothing.
  struct Track {
    explicit Track(int smoothing_window) : smoother(smoothing_window) {}
    Mode mode = Mode::kRecognize;
    Side tracked = Side::kNone;
    int level = -1;
    cv::Point current{-1, -1};                          // the face window centre at level, this frame
    prediction::LinearPredictor<cv::Point2d> position;  // at level
    prediction::LinearPredictor<double> disparity;
    smoothing::MedianFilter smoother;
    int user = 0;  // the user tracked (or last tracked)
    int bank = 0;  // and the bank that locked on them
    // Where the face was last located (level-0 centre in that side's image): recognition descends from
    // there too, until the next lock.
    Side last_side = Side::kNone;
    cv::Point2d last_seen{-1, -1};
  };
  SideState& side(int user, int bank, Side s);
  const SideState& side(int user, int bank, Side s) const;
  // Every user's recognition of both sides over every level: the (user, side, level) scans as tasks,
  // then each user's and side's best in level order (ties to the lower level; the background test on a
  // window that would be best). l[u], r[u]: user u's candidates.
  // lb[u], rb[u]: the bank of user u whose window each side's candidate is.
  // `skip` (when given): users not scanned (they are tracked); `hint(u, side)`: where user u's scan
  // descends from on that side at level 0 ((-1, -1): nowhere).
  // `run` (when given): who runs the scans instead of the tracker's task runner.
  void recognize(const ImagePyramid& left, const ImagePyramid& right, std::vector<SideCandidate>& l,
                 std::vector<SideCandidate>& r, std::vector<int>& lb, std::vector<int>& rb,
                 const std::vector<char>* skip = nullptr,
                 const std::function<cv::Point2d(int, Side)>& hint = {}, const TaskRunner* run = nullptr);
  // The user a frame's candidates lock on (with one user, 0: lock_on arbitrates), or -1 with several
  // users when none is within the identification ratio; `identification`: the best user's ratio (set
  // with several users only).
  int pick_user(const std::vector<SideCandidate>& l, const std::vector<SideCandidate>& r,
                const std::vector<int>& lb, const std::vector<int>& rb, const std::vector<char>* skip,
                double& identification) const;
  // recognize(), then the lock: arbitration (arbitration.hpp) between the two sides, with several users
  // the best user within the identification threshold; on a lock, TRACK mode from this frame on.
  // Several tracks: `skip` and `hint` as recognize(); `filter(u, side, c)` may drop user u's candidate c.
  bool recognize_and_lock(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right,
                          const std::vector<char>* skip = nullptr,
                          const std::function<cv::Point2d(int, Side)>& hint = {},
                          const std::function<void(int, Side, SideCandidate&)>& filter = {});
  void locate_3d(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right, bool tracking);
  void lose(Track& t);
  bool lock_on(Track& t, Pose& pose, int user, const SideCandidate& l, const SideCandidate& r, int bank_l,
               int bank_r);
  // TRACK mode on `user`'s bank at (s, level, position): the state of a lock.
  void start_track(Track& t, int user, int bank, Side s, int level, cv::Point position);
  // A one-track frame located by t: the pose's track fields, its stereo (locate_3d), where it was seen.
  void finish_located(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right,
                      bool tracking);
  // The TRACK step of one track: false when it lost the face (the track is then in RECOGNIZE mode).
  bool track_step(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right);
  void add_plan(const Track& t, int64_t frame_id, FramePlan& plan) const;
  // Several tracks: one frame (see the header comment).
  void process_tracks(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right,
                      std::vector<Pose>& poses);
  // A located pose's face window at level 0 in the left image (a right-side one moved by its
  // disparity: this frame's, else the predicted one); empty when it cannot be placed there.
  cv::Rect left_window(const Track& t, const Pose& p) const;
  // How well track t's own recognizer (its user's locking bank, on its side) matches its window this
  // frame: confidence over that bank's impostor level (lower is better).
  double own_ratio(const Track& t, const ImagePyramid& left, const ImagePyramid& right) const;

  std::vector<User> users_;
  std::vector<std::pair<int, int>> units_;  // every (user, bank), users in order, then banks
  TrackerConfig config_;
  cv::Size image_;
  const kernels::Table* kernels_;
  TaskRunner run_;
  std::unique_ptr<Recognizer> recognizer_;
  stereo::StereoMatcher matcher_;
  stereo::Triangulator triangulator_;
  pyramid::Pyramid pyramid_;
  int d_min_ = 0, d_max_ = 0;

  std::vector<Track> tracks_;  // max_users() of them; the first is the one-user tracker's
  int64_t last_frame_ = -1;    // the frame process() saw last
  bool defer_ = false;         // set_defer_recognition
  // Several tracks: where each user was last located (level-0 centre, side), for their recognition.
  std::vector<std::pair<Side, cv::Point2d>> user_seen_;
  // Several tracks: the masked copies of a frame's levels that recognition reads (reused buffers).
  ImagePyramid masked_left_, masked_right_;
};

}  // namespace headtrack::track
