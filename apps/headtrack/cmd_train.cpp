// `headtrack train`: a user's profile from a training recording (thesis 5.2.1, 5.2.2), or from live
// cameras (`--input aravis:...`): the training frames are then recorded first, in memory (optionally
// kept as a recording, --keep-recording), and `--view` shows the user the cameras, the ellipse that
// seeds training and the progress (engine/view/training_view.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "calib/stereo_calibration.hpp"
#include "cli.hpp"
#include "engine/view/training_view.hpp"
#include "input/open_input.hpp"
#include "interrupt.hpp"
#include "io/frame_source.hpp"
#include "io/recording.hpp"
#include "log.hpp"
#include "progress.hpp"
#include "track/front_end.hpp"
#include "track/lamstar_recognizer.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"
#include "view_page.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct TrainArgs {
  std::string input, user, profiles, ellipse_left, ellipse_right, calib, shading, cascade;
  std::string recognizer = "som", lamstar_window = "64x85", bank_split = "time";
  int banks = 1;
  bool auto_ellipse = false;
  bool force = false;
  bool add = false;
  int frames = 512;
  uint64_t seed = 1;
  // Live cameras.
  double fps = 100;
  double countdown_s = 3;
  std::string keep_recording, frame_format = "png", view;
};

// The frontal face of `left` OpenCV's stock Haar cascade is surest of (the most neighbouring
// detections merged into it; of as many, the largest), its box narrowed to the thesis's face proportions
// (the cascade's box is square; a face is taller); none when it finds no face. Not the largest: on the
// README's simulated training scene the cascade also fires on the background, on a box larger than the
// face but with 8-9 neighbours where the face has 48-66.
std::optional<track::Ellipse> find_face(const cv::Mat& left, cv::CascadeClassifier& cascade) {
  std::vector<cv::Rect> faces;
  std::vector<int> neighbours;
  cascade.detectMultiScale(left, faces, neighbours, 1.1, 3, 0, cv::Size(24, 24));
  if (faces.empty() || neighbours.size() != faces.size()) return std::nullopt;
  size_t best = 0;
  for (size_t i = 1; i < faces.size(); ++i)
    if (neighbours[i] > neighbours[best] ||
        (neighbours[i] == neighbours[best] && faces[i].area() > faces[best].area()))
      best = i;
  const cv::Rect f = faces[best];
  const int w = std::max(8, f.width * 3 / 4), h = std::max(8, f.height * 5 / 4);
  return track::Ellipse{{f.x + f.width / 2, f.y + f.height / 2}, {w & ~1, h & ~1}};
}

cv::CascadeClassifier load_cascade(const std::string& file) {
  cv::CascadeClassifier cascade;
  if (!cascade.load(file)) throw Error("--cascade " + file + ": cannot load the face cascade");
  return cascade;
}

// --auto-ellipse on a recording: the face of its first left frame.
track::Ellipse auto_ellipse(const std::string& input, const std::string& cascade_file) {
  auto source = input::open_input(input).source;
  cv::Mat l, r;
  io::FrameInfo info;
  if (!source->read(l, r, info)) throw Error(input + ": no frame to place the ellipse on");
  cv::CascadeClassifier cascade = load_cascade(cascade_file);
  const auto e = find_face(l, cascade);
  if (!e) throw Error(input + ": no face found on the first left frame: give --ellipse-left cx,cy,w,h");
  return *e;
}

cv::Rect2d box_of(const track::Ellipse& e) {
  return {e.centre.x - e.size.width / 2.0, e.centre.y - e.size.height / 2.0,
          static_cast<double>(e.size.width), static_cast<double>(e.size.height)};
}

// The frames recorded from live cameras, held in memory and read by training like a recording.
class HeldFrames final : public io::FrameSource {
 public:
  HeldFrames(cv::Size size, double fps, std::string from) : size_(size), fps_(fps), from_(std::move(from)) {}
  void add(const cv::Mat& left, const cv::Mat& right, io::FrameInfo info) {
    info.frame_id = static_cast<int64_t>(info_.size());
    left_.push_back(left.clone());  // a live frame is a view of the camera's buffer, which goes back
    right_.push_back(right.clone());
    info_.push_back(info);
  }
  int count() const { return static_cast<int>(info_.size()); }
  // Camera frames that came between the pairs held and were not taken (gaps in the left camera's
  // timestamps longer than a period of `fps`): the machine was too busy to take every frame.
  int64_t missed(double fps) const {
    if (!(fps > 0)) return 0;
    const double period = 1e9 / fps;
    int64_t n = 0;
    for (size_t i = 1; i < info_.size(); ++i) {
      const double gap = static_cast<double>(info_[i].left_timestamp_ns - info_[i - 1].left_timestamp_ns);
      n += std::max<int64_t>(0, std::llround(gap / period) - 1);
    }
    return n;
  }
  const cv::Mat& left(int i) const { return left_[static_cast<size_t>(i)]; }
  const cv::Mat& right(int i) const { return right_[static_cast<size_t>(i)]; }
  const io::FrameInfo& info(int i) const { return info_[static_cast<size_t>(i)]; }

  cv::Size size() const override { return size_; }
  double fps() const override { return fps_; }
  int64_t frame_count() const override { return count(); }
  std::string describe() const override { return from_; }
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override {
    if (next_ >= info_.size()) return false;
    left = left_[next_];
    right = right_[next_];
    info = info_[next_++];
    return true;
  }

 private:
  cv::Size size_;
  double fps_;
  std::string from_;
  std::vector<cv::Mat> left_, right_;
  std::vector<io::FrameInfo> info_;
  size_t next_ = 0;
};

// What the training page is shown, and how.
struct Page {
  engine::view::TrainingView* view = nullptr;
  engine::view::TrainingState state;
  // Shows the raw pair as training will see it (shading-corrected, rectified), when the page takes
  // images at this moment; otherwise only the state.
  void show_raw(track::Rig& rig, const cv::Mat& l, const cv::Mat& r, bool force = false) {
    if (view == nullptr) return;
    if (!force && !view->images_due()) {
      view->update(state);
      return;
    }
    rig.left->rectify(rig.left->shade(l, scratch_l), pyr_l);
    rig.right->rectify(rig.right->shade(r, scratch_r), pyr_r);
    view->show(pyr_l.level[0], pyr_r.level[0], state, true);
  }
  void update() {
    if (view != nullptr) view->update(state);
  }

 private:
  cv::Mat scratch_l, scratch_r;
  track::ImagePyramid pyr_l, pyr_r;
};

struct LiveFrames {
  std::unique_ptr<HeldFrames> frames;
  track::Ellipse left;  // the seed: the one given, or the face found on the first recorded frame
  double seconds = 0;   // from the first frame recorded to the last
};

// Records options.frames pairs from live cameras. First, until the countdown ends, the page shows the
// cameras and the ellipse (given, or with --auto-ellipse the face found, looked for about ten times a
// second; the countdown starts once a face is found); then the recording starts, with --auto-ellipse at
// the first frame the cascade finds a face on. Ctrl-C throws Interrupted.
LiveFrames record_live(const TrainArgs& a, const input::Input& in, track::Rig& rig,
                       const std::optional<track::Ellipse>& given, Page& page) {
  std::optional<cv::CascadeClassifier> cascade;
  if (!given) cascade = load_cascade(a.cascade);
  TerminalProgress progress;  // show() throws Interrupted after Ctrl-C
  InterruptGuard guard;
  cv::Mat l, r;
  io::FrameInfo info;
  Clock::time_point last_pair = Clock::now();
  bool stalled = false;
  // The next pair; false after 100 ms without one (the page then says so after a second).
  const auto next = [&]() {
    throw_if_interrupted();
    if (in.live->poll(l, r, info, 100) == capture::LiveSource::PollResult::kPair) {
      last_pair = Clock::now();
      if (stalled) page.state.message.clear();
      stalled = false;
      return true;
    }
    if (Clock::now() - last_pair > std::chrono::seconds(1)) {
      stalled = true;
      page.state.message =
          "no frames from the cameras for " + fmt::format("{:.0f}", seconds_since(last_pair)) + " s";
      page.update();
      progress.show(fmt::format("training {}: waiting for frames from the cameras", a.user));
    }
    return false;
  };
  auto& st = page.state;
  st.frames = a.frames;
  if (!a.ellipse_right.empty()) st.right = box_of(track::parse_ellipse(a.ellipse_right));
  const auto countdown =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(a.countdown_s));
  std::optional<Clock::time_point> recording_at;
  if (given) recording_at = Clock::now() + countdown;
  Clock::time_point last_look{};
  std::optional<track::Ellipse> seen = given;
  while (!recording_at || Clock::now() < *recording_at) {
    if (!next()) continue;
    const auto now = Clock::now();
    if (cascade && now - last_look >= std::chrono::milliseconds(100)) {
      last_look = now;
      seen = find_face(l, *cascade);
      if (seen && !recording_at) recording_at = now + countdown;
    }
    st.left = seen ? std::optional(box_of(*seen)) : std::nullopt;
    if (recording_at) {
      st.phase = "countdown";
      st.countdown_s = std::chrono::duration<double>(*recording_at - now).count();
      st.message = seen ? "" : "no face found on the last frame: face the cameras";
      progress.show(fmt::format("training {}: recording starts in {:.1f} s", a.user, st.countdown_s));
    } else {
      st.phase = "waiting";
      st.message =
          "looking for a face (OpenCV's frontal-face cascade): sit in front of the cameras, facing them";
      progress.show(fmt::format("training {}: looking for a face", a.user));
    }
    page.show_raw(rig, l, r);
  }
  LiveFrames out;
  out.frames = std::make_unique<HeldFrames>(
      in.source->size(), in.live->current_fps(),
      fmt::format("{} (live, {} frames recorded by train)", in.source->describe(), a.frames));
  st.countdown_s = -1;
  st.message.clear();
  Clock::time_point first{};
  while (out.frames->count() < a.frames) {
    if (!next()) continue;
    if (out.frames->count() == 0) {
      if (cascade) {
        seen = find_face(l, *cascade);
        if (!seen) {
          st.phase = "waiting";
          st.left.reset();
          st.message =
              "no face found on this frame: face the cameras; the recording starts at the first face";
          page.show_raw(rig, l, r);
          progress.show(fmt::format("training {}: looking for a face to start on", a.user));
          continue;
        }
      }
      out.left = *seen;
      st.left = box_of(out.left);
      st.message.clear();
      first = Clock::now();
    }
    out.frames->add(l, r, info);
    st.phase = "recording";
    st.recorded = out.frames->count();
    const bool edge = st.recorded == 1 || st.recorded == a.frames;
    page.show_raw(rig, l, r, edge);
    progress.show(fmt::format("training {}: recording {}/{} frames", a.user, st.recorded, a.frames), edge);
  }
  out.seconds = seconds_since(first);
  return out;
}

// --keep-recording: the recorded frames as a recording folder (written to a temporary name and renamed
// into place), with the rig's calibration as its calib.yml.
void keep_recording(const TrainArgs& a, const HeldFrames& frames, const track::Rig& rig, Page& page) {
  TerminalProgress progress;
  io::RecordingWriter w(a.keep_recording, frames.size(), frames.fps(), frames.describe(), a.force,
                        *io::parse_frame_format(a.frame_format));
  page.state.phase = "saving";
  page.state.message = "keeping the recording in " + a.keep_recording;
  page.update();
  for (int i = 0; i < frames.count(); ++i) {
    progress.show(fmt::format("training {}: keeping the recording {}/{} frames", a.user, i, frames.count()));
    w.write(frames.left(i), frames.right(i), frames.info(i));
  }
  calib::save_calibration(rig.calibration, w.staging_dir() / "calib.yml");
  w.finish();
  progress.show(fmt::format("training {}: kept the recording", a.user), true);
  fmt::print("kept the recording: {} ({} frames)\n", a.keep_recording, frames.count());
}

void print_lamstar_report(const track::LamstarTraining::Result& r) {
  fmt::print("LAMSTAR networks (thesis chapter 6) trained in {:.2f} s more, window {}x{}:\n", r.seconds,
             r.left.params().window.width, r.left.params().window.height);
  for (const auto* rep : {&r.left_report, &r.right_report}) {
    std::string neurons;
    for (size_t n : rep->neurons) neurons += fmt::format("{}{}", neurons.empty() ? "" : " ", n);
    size_t overflow = 0;
    for (size_t o : rep->overflows) overflow += o;
    fmt::print(
        "  {}: {} face and {} background windows; neurons per module {} ({} background sub-patterns found "
        "their "
        "module full); threshold {:.3f}; training faces below it {}, median margin {:.3f}\n",
        rep == &r.left_report ? "left" : "right", rep->faces, rep->backgrounds, neurons, overflow,
        rep->threshold, rep->faces_missed, rep->face_margin_median);
  }
}

void run_train(const TrainArgs& a, const CLI::App& cmd) {
  if (!track::valid_user_name(a.user)) {
    throw UsageError("--user '" + a.user + "': use letters, digits, '-', '_' and '.', not starting with '.'");
  }
  const bool live = input::is_camera_input(a.input);
  if (!live) {
    for (const char* flag : {"--fps", "--countdown", "--keep-recording"})
      if (cmd.count(flag) > 0)
        throw UsageError(std::string(flag) + " is for live cameras (--input " +
                         "aravis:LEFT,RIGHT); --input " + a.input + " is a recording");
  } else if (a.calib.empty()) {
    throw UsageError("--input " + a.input + ": live cameras need the rig's stereo calibration: pass --calib");
  }
  if (cmd.count("--frame-format") > 0 && a.keep_recording.empty())
    throw UsageError("--frame-format is how --keep-recording stores the frames: give --keep-recording DIR");
  const fs::path profiles(a.profiles);
  // Where the profile (and a kept recording) goes is checked before the work, not after it.
  if (fs::exists(profiles) && !fs::is_directory(profiles))
    throw Error("--profiles " + a.profiles + ": exists and is not a folder");
  if (!fs::exists(profiles) && !fs::is_directory(fs::absolute(profiles).parent_path()))
    throw Error("--profiles " + a.profiles + ": its folder " + fs::absolute(profiles).parent_path().string() +
                " does not exist");
  if (a.add && !fs::exists(profiles / a.user))
    throw Error("--add: no profile for '" + a.user + "' in " + a.profiles +
                " to add this session's banks to");
  if (!a.force && !a.add && fs::exists(profiles / a.user)) {
    throw Error("a profile for '" + a.user + "' exists in " + a.profiles +
                " (--force replaces it, --add adds this session's banks to it)");
  }
  if (!a.keep_recording.empty()) {
    const fs::path k(a.keep_recording);
    std::error_code ec;
    if (fs::exists(fs::symlink_status(k, ec)) && !a.force)
      throw Error("--keep-recording " + a.keep_recording + " already exists (--force replaces it)");
    if (!fs::is_directory(fs::absolute(k).parent_path()))
      throw Error("--keep-recording " + a.keep_recording + ": its folder " +
                  fs::absolute(k).parent_path().string() + " does not exist");
  }
  const engine::view::Address view_at = a.view.empty() ? engine::view::Address{} : view_address(a.view);
  track::TrainOptions opt;
  opt.user = a.user;
  opt.frames = a.frames;
  opt.seed = a.seed;
  opt.banks = a.banks;
  opt.bank_split = track::parse_bank_split(a.bank_split);  // CLI11 checked the spelling
  if (a.banks > 1 && a.frames < a.banks * track::kMinBankFrames) {
    throw UsageError(fmt::format("--banks {}: needs at least {} training frames ({} a bank), --frames is {}",
                                 a.banks, a.banks * track::kMinBankFrames, track::kMinBankFrames, a.frames));
  }
  if (a.banks > 1 && a.recognizer == "lamstar")
    throw UsageError("--banks K > 1 is for the SOM recognizers; --recognizer lamstar trains one detector");
  std::optional<track::Ellipse> given;
  try {
    if (!a.ellipse_left.empty()) given = track::parse_ellipse(a.ellipse_left);
    if (!a.ellipse_right.empty()) opt.right = track::parse_ellipse(a.ellipse_right);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--ellipse-left/--ellipse-right: ") + e.what());
  }
  if (a.add && a.recognizer == "lamstar")
    throw UsageError("--add adds SOM recognizer banks; --recognizer lamstar trains a profile of its own");
  input::Input in;
  if (live) {
    input::InputOptions o;
    o.cameras.fps = a.fps;
    in = input::open_input(a.input, o);
  } else {
    opt.left = given ? *given : auto_ellipse(a.input, a.cascade);
    if (!given)
      log::info("auto ellipse (left): {},{},{},{}", opt.left.centre.x, opt.left.centre.y, opt.left.size.width,
                opt.left.size.height);
    in = input::open_input(a.input);
  }
  track::Rig rig = track::open_rig(a.input, in.source->size(),
                                   a.calib.empty() ? std::nullopt : std::optional<fs::path>(a.calib),
                                   a.shading.empty() ? std::nullopt : std::optional<fs::path>(a.shading));
  // --add: the profile this session's banks go to, read (and checked: its rig) before the work.
  std::optional<track::Profile> base;
  if (a.add) {
    base = track::load_profile(profiles, a.user, rig.id);
    // With --auto-ellipse: the cascade's centre, the profile's window (live cameras: once recorded).
    if (!live && a.auto_ellipse) opt.left.size = base->face;
    if ((given && given->size != base->face) || (!live && opt.left.size != base->face) ||
        (opt.right && opt.right->size != base->face)) {
      throw UsageError(fmt::format("--add: the profile's face window is {}x{}; give the ellipses that size",
                                   base->face.width, base->face.height));
    }
    if (base->bank_count() + a.banks > track::kMaxBanks) {
      throw UsageError(fmt::format("--add: the profile has {} banks, --banks {} more would be over {}",
                                   base->bank_count(), a.banks, track::kMaxBanks));
    }
  }
  // --recognizer lamstar: the chapter 6 detector trained beside the SOM networks (which still track).
  std::optional<track::Background> background;
  std::optional<lamstar::LamstarParams> lamstar_params;
  if (a.recognizer == "lamstar") {
    background = track::load_background(profiles, in.source->size());
    if (!background) {
      throw Error(
          "--recognizer lamstar trains on the rig's background snapshot as the non-face cases (thesis 6.9), "
          "and " +
          (profiles / "background").string() +
          " does not exist: take it first with "
          "`headtrack background --input EMPTY --profiles " +
          a.profiles + "`");
    }
    lamstar::LamstarParams lp;
    lp.seed = a.seed;
    int w = 0, h = 0;
    char extra = 0;
    if (std::sscanf(a.lamstar_window.c_str(), "%dx%d%c", &w, &h, &extra) != 2 || w < 8 || h < 8 || w > 128 ||
        h > 128)
      throw Error("--lamstar-window " + a.lamstar_window + ": expected WxH, 8 to 128 pixels each");
    lp.window = {w, h};
    lamstar_params = lp;
  }
  // --view: the training page.
  Page page;
  std::unique_ptr<engine::view::TrainingView> view;
  if (!a.view.empty()) {
    engine::view::SceneInfo scene = engine::view::scene_info(
        rig, track::TrackerConfig{}, given ? given->size : cv::Size(), in.source->size());
    scene.source = in.source->describe();
    scene.user = a.user;
    scene.cameras = live;
    scene.fps = in.source->fps();
    scene.frames = a.frames;
    try {
      view =
          std::make_unique<engine::view::TrainingView>(engine::view::ViewOptions{view_at}, std::move(scene));
    } catch (const std::runtime_error& e) {
      throw Error(e.what());  // names --view and the address
    }
    page.view = view.get();
    fmt::print("view: the training page at {}\n", view->url());
    std::fflush(stdout);
  }
  const auto failed = [&](const std::string& why) {
    page.state.phase = "failed";
    page.state.message = why;
    page.update();
    if (view) view->flush();
  };
  io::FrameSource* source = in.source.get();
  std::unique_ptr<HeldFrames> held;
  if (live) {
    LiveFrames recorded = [&] {
      try {
        return record_live(a, in, rig, given, page);
      } catch (const Interrupted&) {
        failed("interrupted while recording: no profile written");
        throw Interrupted(std::string("interrupted by ") + interrupt_name() +
                          " while recording the training frames: no profile written");
      }
    }();
    const capture::CaptureStats cs = in.live->stats();
    int64_t dropped = 0;
    for (const int64_t d : cs.dropped) dropped += d;
    const int n = recorded.frames->count();
    fmt::print(
        "recorded {} frames of {}x{} in {:.2f} s ({:.1f} fps) from {}; {} camera frames between them not "
        "taken\n",
        n, in.source->size().width, in.source->size().height, recorded.seconds,
        recorded.seconds > 0 ? (n - 1) / recorded.seconds : 0.0, in.source->describe(),
        recorded.frames->missed(recorded.frames->fps()));
    fmt::print(
        "capture: {} pairs made and {} camera frames dropped since the cameras opened (the newest pair is "
        "taken, older ones dropped, while the face is looked for)\n",
        cs.paired, dropped);
    in.source.reset();  // the cameras stop streaming: training has the cores
    in.live = nullptr;
    held = std::move(recorded.frames);
    source = held.get();
    opt.left = recorded.left;
    if (base) opt.left.size = base->face;  // --add: the profile's window (a given one was checked to be)
    if (!given)
      log::info("auto ellipse (left) on the first recorded frame: {},{},{},{}", opt.left.centre.x,
                opt.left.centre.y, opt.left.size.width, opt.left.size.height);
    if (!a.keep_recording.empty()) {
      try {
        keep_recording(a, *held, rig, page);
      } catch (const Interrupted&) {
        failed("interrupted while keeping the recording: nothing written");
        throw Interrupted(std::string("interrupted by ") + interrupt_name() +
                          " while keeping the recording: " + a.keep_recording +
                          " and the profile not written");
      }
    }
  }
  std::optional<track::LamstarTraining> lamstar;
  if (lamstar_params) {
    try {
      lamstar.emplace(opt.left.size, *lamstar_params);
    } catch (const std::invalid_argument& e) {
      throw Error(std::string("--lamstar-window ") + a.lamstar_window + ": " + e.what());
    }
    opt.on_frame = lamstar->hook();
  }
  auto& st = page.state;
  st.phase = "training";
  st.frames = a.frames;
  st.step = "frames";
  st.message.clear();
  if (view) {
    // The frames the collectors follow, with the face window each took.
    opt.on_frame = [&page, face = opt.left.size, lamstar_hook = opt.on_frame](
                       const cv::Mat& l, const cv::Mat& r, cv::Point cl, cv::Point cr) {
      if (lamstar_hook) lamstar_hook(l, r, cl, cr);
      page.state.left = box_of({cl, face});
      page.state.right = box_of({cr, face});
      page.view->show(l, r, page.state);
    };
  }
  TerminalProgress progress;
  track::Profile p;
  std::optional<track::LamstarTraining::Result> lamstar_result;
  try {
    p = track::train_user(*source, rig, opt, [&](int done, int total, const char* what) {
      st.trained = done;
      st.step = what;
      page.update();
      progress.show(fmt::format("training {}: {} {}/{}", a.user, what, done, total), false);
    });
    if (lamstar) {
      progress.show(fmt::format("training {}: LAMSTAR networks", a.user), false);
      lamstar_result.emplace(lamstar->train(*background));
    }
    throw_if_interrupted();  // a signal during the last bank: no profile either
  } catch (const Interrupted&) {
    failed("interrupted while training: no profile written");
    throw Interrupted(std::string("interrupted by ") + interrupt_name() +
                      " while training: no profile written");
  } catch (const std::invalid_argument& e) {
    failed(e.what());
    throw Error(e.what());
  } catch (const std::exception& e) {
    failed(e.what());
    throw;
  }
  const fs::path folder = profiles / a.user;
  // What is saved: this session's profile, or with --add the existing one with this session's banks.
  if (base) {
    try {
      track::add_banks(*base, p);
    } catch (const std::invalid_argument& e) {
      throw Error("--add: " + std::string(e.what()));
    }
  }
  const track::Profile& out = base ? *base : p;
  track::save_profile(profiles, out, [&](const fs::path& staging) {
    if (lamstar_result) track::LamstarTraining::save(*lamstar_result, staging);
    if (!base) return;
    // The profile is replaced whole: what it held beside the SOM banks (its LAMSTAR models) goes along.
    for (Side s : {Side::kLeft, Side::kRight}) {
      const fs::path model = track::lamstar_model_file(folder, s);
      if (fs::exists(model)) fs::copy_file(model, track::lamstar_model_file(staging, s));
    }
  });
  progress.show(fmt::format("training {}: done", a.user), true);
  fmt::print("trained '{}' from {} frames of {} in {:.2f} s\n", p.user, p.training_frames, p.trained_from,
             p.training_seconds);
  fmt::print(
      "face {}x{}; training confidence: recognizer median {:.2f}% max {:.2f}%, detector median {:.2f}% max "
      "{:.2f}%\n",
      p.face.width, p.face.height, p.recognizer_confidence_median, p.recognizer_confidence_max,
      p.detector_confidence_median, p.detector_confidence_max);
  fmt::print(
      "first frame: face centre left ({},{}) right ({},{}) after the head tracker; {} corrections by it\n",
      p.first_left.x, p.first_left.y, p.first_right.x, p.first_right.y, p.corrections);
  if (base) {
    fmt::print("added this session's {} bank(s) to the profile of '{}'\n", p.bank_count(), out.user);
  }
  if (out.bank_count() > 1) {
    std::string sizes = fmt::format("{}", out.bank0_frames);
    for (const track::ExtraBank& b : out.extra_banks) sizes += fmt::format(", {}", b.frames);
    fmt::print("{} recognizer banks per camera, parted by {}: {} frames\n", out.bank_count(),
               track::to_string(out.bank_split), sizes);
  }
  if (a.banks > p.bank_count()) {
    fmt::print(
        "note: {} banks asked, {} made: the face windows fell into fewer clusters of at least {} frames\n",
        a.banks, p.bank_count(), track::kMinBankFrames);
  }
  if (lamstar_result) print_lamstar_report(*lamstar_result);
  fmt::print("profile: {}\n", (profiles / p.user).string());
  if (view) {
    st.phase = "done";
    st.step.clear();
    st.message = "profile written: " + (profiles / p.user).string();
    page.update();
    view->flush();
    serve_until_interrupted("training done; the page shows the result", view->url());
  }
}

void add_train_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("train",
                                 "Train a user's profile from a recording of the user moving slowly "
                                 "through head poses (thesis 5.2.1: 512 frames)");
  auto a = std::make_shared<TrainArgs>();
  cmd->add_option("--input", a->input,
                  "The training frames: " + input::input_spellings() +
                      "; live cameras: the frames are recorded first (--frames of them, at --fps)")
      ->required();
  cmd->add_option("--user", a->user, "The user's name (a folder in --profiles)")->required();
  cmd->add_option("--profiles", a->profiles, "The profiles folder (several users side by side)")->required();
  auto* el = cmd->add_option("--ellipse-left", a->ellipse_left,
                             "The face on the first left frame: centre and size of its box, cx,cy,w,h");
  cmd->add_option("--ellipse-right", a->ellipse_right,
                  "The face on the first right frame (default: found by stereo matching of the left one)");
  auto* ae = cmd->add_flag("--auto-ellipse", a->auto_ellipse,
                           "Place the left ellipse with OpenCV's stock frontal-face cascade instead");
  cmd->add_option("--cascade", a->cascade, "The cascade for --auto-ellipse")
      ->default_val("/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml");
  el->excludes(ae);
  cmd->add_option("--frames", a->frames, "Training frames")->default_val(512)->check(CLI::Range(16, 100000));
  cmd->add_option("--calib", a->calib, "Stereo calibration (default: calib.yml of the recording)");
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->add_option("--seed", a->seed, "Seed of the SOM training (and of the LAMSTAR presentation order)")
      ->default_val(1);
  cmd->add_option(
         "--recognizer", a->recognizer,
         "som: the SOM recognizers of thesis 5.2; lamstar: also the modified LAMSTAR detector of thesis "
         "chapter 6, trained on the same face windows and on the background snapshot (take it first with "
         "`headtrack background`), for `track --recognizer lamstar`")
      ->check(CLI::IsMember({"som", "lamstar"}))
      ->capture_default_str();
  cmd->add_option(
         "--lamstar-window", a->lamstar_window,
         "The LAMSTAR detector's internal window WxH (thesis 6.9: 64x85); face windows are resized to it")
      ->capture_default_str();
  cmd->add_option("--fps", a->fps, "Live cameras: their frame rate while the training frames are recorded")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--countdown", a->countdown_s,
                  "Live cameras: seconds the cameras and the ellipse are shown (--view) before the recording "
                  "starts, once the ellipse is known (with --auto-ellipse: once a face is found)")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  cmd->add_option("--keep-recording", a->keep_recording,
                  "Live cameras: also keep the recorded frames as a recording folder DIR (with the rig's "
                  "calib.yml), e.g. to train again from it");
  add_frame_format_option(*cmd, a->frame_format);
  add_view_option(cmd, a->view)
      ->description(
          "Serve the training page on [HOST:]PORT: the cameras with the ellipse that seeds training, the "
          "frames recorded of N, then training's progress (alone: 127.0.0.1:8080, this machine only); the "
          "page stays up after training until Ctrl-C");
  cmd->add_option("--banks", a->banks,
                  "Recognizer banks per camera (thesis 7.2): K sets of the three networks, each trained from "
                  "one part of the session (--bank-split); in tracking every bank of both cameras competes "
                  "and the winning bank follows the face. 1: one set from the whole session")
      ->default_val(1)
      ->check(CLI::Range(1, track::kMaxBanks));
  cmd->add_option("--bank-split", a->bank_split,
                  "How --banks K parts the session: time (K consecutive stretches, e.g. a session that "
                  "turns the head left, then centre, then right) or appearance (K clusters of the face "
                  "windows, wherever in the session they are)")
      ->check(CLI::IsMember({"time", "appearance"}))
      ->capture_default_str();
  auto* force = cmd->add_flag("--force", a->force,
                              "Replace an existing profile of the same user (and --keep-recording DIR)");
  cmd->add_flag("--add", a->add,
                "Add this session's recognizer banks (--banks of them) to the user's existing profile "
                "instead of replacing it (another day, glasses, another light); the face window must be the "
                "profile's, and it is replaced whole or not at all")
      ->excludes(force);
  cmd->callback([a, cmd] {
    if (a->ellipse_left.empty() && !a->auto_ellipse)
      throw UsageError("give --ellipse-left cx,cy,w,h or --auto-ellipse");
    run_train(*a, *cmd);
  });
}

const CommandRegistration kTrainRegistration{50, add_train_command};

}  // namespace
}  // namespace headtrack::app
