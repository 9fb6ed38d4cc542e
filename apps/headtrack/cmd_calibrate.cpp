// `headtrack calibrate stereo|shading|check`: the stereo calibration from chessboard pairs (calib.yml),
// the shading calibration from black and white recordings (thesis 4.2.3), and a check of a calib.yml
// against chessboard pairs it was not made from.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <regex>
#include <string>

#include "calib/chessboard.hpp"
#include "calib/stereo_calibration.hpp"
#include "cli.hpp"
#include "input/open_input.hpp"
#include "io/frame_source.hpp"
#include "progress.hpp"
#include "shading/shading_calibration.hpp"

namespace headtrack::app {
namespace {

namespace fs = std::filesystem;

calib::Board parse_board(const std::string& board, double square) {
  static const std::regex kBoard(R"((\d{1,3})[xX](\d{1,3}))");
  std::smatch m;
  if (!std::regex_match(board, m, kBoard)) {
    throw UsageError(fmt::format("--board {}: expected COLUMNSxROWS of inner corners, e.g. 9x6", board));
  }
  const int cols = std::stoi(m[1]), rows = std::stoi(m[2]);
  if (cols < 2 || rows < 2) throw UsageError(fmt::format("--board {}: at least 2x2 inner corners", board));
  if (!(square > 0) || !std::isfinite(square))
    throw UsageError(fmt::format("--square {}: must be a positive size", square));
  return calib::Board{{cols, rows}, square};
}

calib::StereoViews detect(const std::string& pairs_dir, const calib::Board& board) {
  const auto pairs = calib::find_image_pairs(pairs_dir);
  fmt::print("{} pairs in {}\n", pairs.size(), pairs_dir);
  TerminalProgress progress;
  auto views = calib::detect_views(
      pairs, board.inner_corners, [&](size_t done, size_t total, const std::string& name) {
        progress.show(fmt::format("finding corners: {}/{} (pair {})", done, total, name), done == total);
      });
  for (const auto& s : views.skipped) fmt::print("skipped {}\n", s);
  return views;
}

// ---- calibrate stereo -------------------------------------------------------------------------------

struct StereoOptions {
  std::string pairs, board = "9x6", out;
  double square = 0;
  size_t min_pairs = 5;
  bool force = false;
};

void run_stereo(const StereoOptions& o) {
  const calib::Board board = parse_board(o.board, o.square);
  const fs::path out(o.out);
  std::error_code ec;
  if (fs::exists(out, ec) && !o.force)
    throw Error(fmt::format("--out {} already exists (use --force to replace it)", o.out));
  const fs::path out_dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(out_dir, ec))
    throw Error(fmt::format("--out {}: folder {} does not exist", o.out, out_dir.string()));

  const calib::StereoViews views = detect(o.pairs, board);
  fmt::print("calibrating from {} pairs of {}x{}...\n", views.views.size(), views.image_size.width,
             views.image_size.height);
  const calib::StereoCalibration c = calib::calibrate_stereo(views, board, o.min_pairs);
  const auto& q = c.quality;
  fmt::print("stereo RMS {:.4f} px (each camera alone: left {:.4f}, right {:.4f})\n", q.rms_px, q.left_rms_px,
             q.right_rms_px);
  fmt::print("per-view RMS (px):\n  {:>8} {:>8} {:>8}\n", "pair", "left", "right");
  for (int i = 0; i < q.per_view_errors.rows; ++i) {
    fmt::print("  {:>8} {:>8.4f} {:>8.4f}\n", q.view_names[static_cast<size_t>(i)],
               q.per_view_errors.at<double>(i, 0), q.per_view_errors.at<double>(i, 1));
  }
  const calib::Rectification r = calib::rectify(c);
  fmt::print("baseline {:.3f} (units of --square), rectified focal length {:.2f} px\n", r.baseline,
             r.focal_px);
  calib::save_calibration(c, out);
  fmt::print("wrote {}\n", o.out);
}

// ---- calibrate check --------------------------------------------------------------------------------

struct CheckOptions {
  std::string calib, pairs, board = "9x6";
  double square = 0;
};

// Triangulates each pair's corners with the calibration: adjacent corners should lie one square apart,
// and after rectification a corner should sit on the same row in both images.
void run_check(const CheckOptions& o) {
  const calib::Board board = parse_board(o.board, o.square);
  const calib::StereoCalibration c = calib::load_calibration(o.calib);
  const calib::StereoViews views = detect(o.pairs, board);
  if (views.image_size != c.image_size) {
    throw Error(fmt::format("--pairs {}: images are {}x{} but {} is for {}x{}", o.pairs,
                            views.image_size.width, views.image_size.height, o.calib, c.image_size.width,
                            c.image_size.height));
  }
  if (views.views.empty()) throw Error(fmt::format("--pairs {}: the board was found in no pair", o.pairs));
  const calib::Rectification r = calib::rectify(c);
  fmt::print("  {:>8} {:>12} {:>9} {:>9} {:>11} {:>9}\n", "pair", "mean square", "error %", "worst %",
             "row diff px", "depth");
  for (const auto& v : views.views) {
    const calib::BoardCheck k = calib::check_view(c, r, v, board);
    fmt::print("  {:>8} {:>12.4f} {:>9.3f} {:>9.2f} {:>11.3f} {:>9.1f}\n", v.name, k.mean_square,
               100 * k.mean_error, 100 * k.worst_error, k.row_diff_px, k.depth);
  }
}

// ---- calibrate shading ------------------------------------------------------------------------------

struct ShadingOptions {
  std::string black, white, out;
  int frames = 512;
  double constant = 230;
  int median_threshold = 0;
  bool force = false;
};

void run_shading(const ShadingOptions& o) {
  const fs::path out(o.out);
  std::error_code ec;
  if (fs::exists(out, ec) && !o.force)
    throw Error(fmt::format("--out {} already exists (use --force to replace it)", o.out));
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw Error(fmt::format("--out {} exists and is not a folder", o.out));
  // A recording folder is named by its absolute path, so shading.yml says where the frames came from.
  auto open = [](const std::string& spec) {
    std::error_code e;
    return input::open_input(fs::is_directory(spec, e) ? fs::absolute(spec).lexically_normal().string()
                                                       : spec)
        .source;
  };
  const auto black = open(o.black);
  const auto white = open(o.white);
  shading::CalibrateOptions options;
  options.max_frames = o.frames;
  options.constant = o.constant;
  options.median.threshold = o.median_threshold;
  shading::ShadingCalibration c;
  {
    TerminalProgress progress;
    c = shading::calibrate(*black, *white, options, [&](const char* which, int done, int total) {
      progress.show(fmt::format("averaging {} frames: {}/{}", which, done, total), false);
    });
  }
  fmt::print("averaged {} black frames of {} and {} white frames of {} ({}x{}, median {})\n",
             c.info.black_frames, c.info.black_source, c.info.white_frames, c.info.white_source, c.size.width,
             c.size.height,
             o.median_threshold < 0    ? "none"
             : o.median_threshold == 0 ? "3x3"
                                       : fmt::format("3x3 above {}", o.median_threshold));
  for (auto cam : {shading::Camera::kLeft, shading::Camera::kRight}) {
    cv::Scalar bm, bs, wm, ws;
    cv::meanStdDev(c.black(cam), bm, bs);
    cv::meanStdDev(c.white(cam), wm, ws);
    cv::Mat dead;
    cv::compare(c.white(cam), c.black(cam), dead, cv::CMP_LE);
    fmt::print(
        "{:>5}: black mean {:.1f}, white mean {:.1f}, white std/mean {:.2f}% (the shading to correct), "
        "{} pixels without signal\n",
        cam == shading::Camera::kLeft ? "left" : "right", bm[0], wm[0], 100 * ws[0] / wm[0],
        cv::countNonZero(dead));
  }
  shading::save_shading(c, out, o.force);
  fmt::print("wrote {}\n", o.out);
}

// ---- registration -----------------------------------------------------------------------------------

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "calibrate", "Calibrate the stereo rig (chessboard pairs) or the shading (black and white recordings)");
  cmd->require_subcommand(1);

  auto so = std::make_shared<StereoOptions>();
  auto* stereo = cmd->add_subcommand("stereo",
                                     "Stereo calibration from chessboard pairs: writes calib.yml "
                                     "(K1 D1 K2 D2 R T, image size, RMS and per-view errors)");
  stereo
      ->add_option("--pairs", so->pairs,
                   "Folder of pairs: leftNN.png with rightNN.png, or left/ and right/ subfolders")
      ->required();
  stereo->add_option("--board", so->board, "Inner corners of the chessboard, COLUMNSxROWS (default 9x6)");
  stereo->add_option("--square", so->square, "Side of one square, in the unit wanted for T (e.g. mm)")
      ->required();
  stereo->add_option("--out", so->out, "calib.yml to write")->required();
  stereo->add_option("--min-pairs", so->min_pairs, "Fewest usable pairs to calibrate from (default 5)")
      ->check(CLI::Range(2, 1000));
  stereo->add_flag("--force", so->force, "Replace --out if it exists");
  stereo->callback([so] { run_stereo(*so); });

  auto co = std::make_shared<CheckOptions>();
  auto* check = cmd->add_subcommand("check",
                                    "Check a calib.yml on chessboard pairs: triangulated square size and "
                                    "rectified row difference per pair");
  check->add_option("--calib", co->calib, "calib.yml to check")->required();
  check
      ->add_option("--pairs", co->pairs,
                   "Folder of chessboard pairs (best: pairs the calibration did not use)")
      ->required();
  check->add_option("--board", co->board, "Inner corners of the chessboard, COLUMNSxROWS (default 9x6)");
  check->add_option("--square", co->square, "Side of one square, in the unit of the calibration's T")
      ->required();
  check->callback([co] { run_check(*co); });

  auto sh = std::make_shared<ShadingOptions>();
  auto* shading = cmd->add_subcommand("shading",
                                      "Shading calibration (thesis 4.2.3): per camera BLACK and WHITE, "
                                      "each a 3x3 median of every frame, then their average");
  shading->add_option("--black", sh->black, "Recording (or any source) of the covered lenses")->required();
  shading
      ->add_option("--white", sh->white, "Recording (or any source) of a flat matte board filling the view")
      ->required();
  shading
      ->add_option(
          "--out", sh->out,
          "Folder to write: left_black.png left_white.png right_black.png right_white.png shading.yml")
      ->required();
  shading->add_option("--frames", sh->frames, "Frames averaged from each recording, at most (default 512)")
      ->check(CLI::Range(1, 1 << 20));
  shading->add_option("--constant", sh->constant, "Grey level of the corrected white field (default 230)")
      ->check(CLI::Range(1.0, 255.0));
  shading
      ->add_option("--median-threshold", sh->median_threshold,
                   "0 (default, the thesis): 3x3 median of every pixel; T > 0: only pixels that differ from "
                   "their 3x3 median by more than T (keeps a per-pixel fixed pattern); -1: no median")
      ->check(CLI::Range(-1, 255));
  shading->add_flag("--force", sh->force, "Replace --out if it exists");
  shading->callback([sh] { run_shading(*sh); });
}

const CommandRegistration kRegistration{30, add_calibrate_command};

}  // namespace
}  // namespace headtrack::app
