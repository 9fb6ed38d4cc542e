// `headtrack train`: a user's profile from a training recording (thesis 5.2.1, 5.2.2).
#include <fmt/format.h>

#include <cstdio>
#include <optional>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "cli.hpp"
#include "input/open_input.hpp"
#include "io/frame_source.hpp"
#include "log.hpp"
#include "progress.hpp"
#include "track/lamstar_recognizer.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

struct TrainArgs {
  std::string input, user, profiles, ellipse_left, ellipse_right, calib, shading, cascade;
  std::string recognizer = "som", lamstar_window = "64x85", bank_split = "time";
  int banks = 1;
  bool auto_ellipse = false;
  bool force = false;
  bool add = false;
  int frames = 512;
  uint64_t seed = 1;
};

// --auto-ellipse: the largest frontal face of the first left frame by OpenCV's stock Haar cascade,
// its box narrowed to the thesis's face proportions (the cascade's box is square; a face is taller).
track::Ellipse auto_ellipse(const std::string& input, const std::string& cascade_file) {
  auto source = input::open_input(input).source;
  cv::Mat l, r;
  io::FrameInfo info;
  if (!source->read(l, r, info)) throw Error(input + ": no frame to place the ellipse on");
  cv::CascadeClassifier cascade;
  if (!cascade.load(cascade_file))
    throw Error("--cascade " + cascade_file + ": cannot load the face cascade");
  std::vector<cv::Rect> faces;
  cascade.detectMultiScale(l, faces, 1.1, 3, 0, cv::Size(24, 24));
  if (faces.empty())
    throw Error(input + ": no face found on the first left frame: give --ellipse-left cx,cy,w,h");
  const cv::Rect f = *std::max_element(
      faces.begin(), faces.end(), [](const cv::Rect& a, const cv::Rect& b) { return a.area() < b.area(); });
  const int w = std::max(8, f.width * 3 / 4), h = std::max(8, f.height * 5 / 4);
  return {{f.x + f.width / 2, f.y + f.height / 2}, {w & ~1, h & ~1}};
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

void run_train(const TrainArgs& a) {
  if (!track::valid_user_name(a.user)) {
    throw UsageError("--user '" + a.user + "': use letters, digits, '-', '_' and '.', not starting with '.'");
  }
  const fs::path profiles(a.profiles);
  // Where the profile goes is checked before the work, not after it.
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
  try {
    if (!a.ellipse_left.empty()) {
      opt.left = track::parse_ellipse(a.ellipse_left);
    } else {
      opt.left = auto_ellipse(a.input, a.cascade);
      log::info("auto ellipse (left): {},{},{},{}", opt.left.centre.x, opt.left.centre.y, opt.left.size.width,
                opt.left.size.height);
    }
    if (!a.ellipse_right.empty()) opt.right = track::parse_ellipse(a.ellipse_right);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--ellipse-left/--ellipse-right: ") + e.what());
  }
  if (a.add && a.recognizer == "lamstar")
    throw UsageError("--add adds SOM recognizer banks; --recognizer lamstar trains a profile of its own");
  auto source = input::open_input(a.input).source;
  track::Rig rig = track::open_rig(a.input, source->size(),
                                   a.calib.empty() ? std::nullopt : std::optional<fs::path>(a.calib),
                                   a.shading.empty() ? std::nullopt : std::optional<fs::path>(a.shading));
  // --add: the profile this session's banks go to, read (and checked: its rig) before the work.
  std::optional<track::Profile> base;
  if (a.add) {
    base = track::load_profile(profiles, a.user, rig.id);
    if (a.auto_ellipse) opt.left.size = base->face;  // the cascade's centre, the profile's window
    if (opt.left.size != base->face || (opt.right && opt.right->size != base->face)) {
      throw UsageError(fmt::format("--add: the profile's face window is {}x{}; give the ellipses that size",
                                   base->face.width, base->face.height));
    }
    if (base->bank_count() + a.banks > track::kMaxBanks) {
      throw UsageError(fmt::format("--add: the profile has {} banks, --banks {} more would be over {}",
                                   base->bank_count(), a.banks, track::kMaxBanks));
    }
  }
  // --recognizer lamstar: the chapter 6 detector trained beside the SOM networks (which still track).
  std::optional<track::LamstarTraining> lamstar;
  std::optional<track::Background> background;
  if (a.recognizer == "lamstar") {
    background = track::load_background(profiles, source->size());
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
    try {
      lamstar.emplace(opt.left.size, lp);
    } catch (const std::invalid_argument& e) {
      throw Error(std::string("--lamstar-window ") + a.lamstar_window + ": " + e.what());
    }
    opt.on_frame = lamstar->hook();
  }
  TerminalProgress progress;
  track::Profile p;
  std::optional<track::LamstarTraining::Result> lamstar_result;
  try {
    p = track::train_user(*source, rig, opt, [&](int done, int total, const char* what) {
      progress.show(fmt::format("training {}: {} {}/{}", a.user, what, done, total), false);
    });
    if (lamstar) {
      progress.show(fmt::format("training {}: LAMSTAR networks", a.user), false);
      lamstar_result.emplace(lamstar->train(*background));
    }
  } catch (const std::invalid_argument& e) {
    throw Error(e.what());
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
}

void add_train_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("train",
                                 "Train a user's profile from a recording of the user moving slowly "
                                 "through head poses (thesis 5.2.1: 512 frames)");
  auto a = std::make_shared<TrainArgs>();
  cmd->add_option("--input", a->input, "The training frames: " + input::input_spellings())->required();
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
  auto* force = cmd->add_flag("--force", a->force, "Replace an existing profile of the same user");
  cmd->add_flag("--add", a->add,
                "Add this session's recognizer banks (--banks of them) to the user's existing profile "
                "instead of replacing it (another day, glasses, another light); the face window must be the "
                "profile's, and it is replaced whole or not at all")
      ->excludes(force);
  cmd->callback([a] {
    if (a->ellipse_left.empty() && !a->auto_ellipse)
      throw UsageError("give --ellipse-left cx,cy,w,h or --auto-ellipse");
    run_train(*a);
  });
}

const CommandRegistration kTrainRegistration{50, add_train_command};

}  // namespace
}  // namespace headtrack::app
