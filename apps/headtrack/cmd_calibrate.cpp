// `headtrack calibrate stereo|shading|check`: the stereo calibration from chessboard pairs (calib.yml),
// the shading calibration from black and white recordings (thesis 4.2.3), and a check of a calib.yml
// against chessboard pairs it was not made from.
#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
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
  const calib::StereoViews views = detect(o.pairs, board);
  const calib::StereoCalibration c = calib::load_calibration_spec(o.calib, views.image_size);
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

// ---- calibrate import / export (OpenCV's stereo_calib files) --------------------------------------

std::optional<cv::Size> parse_size(const std::string& text, const char* flag) {
  if (text.empty()) return std::nullopt;
  static const std::regex kSize(R"((\d{1,5})[xX](\d{1,5}))");
  std::smatch m;
  if (!std::regex_match(text, m, kSize) || std::stoi(m[1]) < 1 || std::stoi(m[2]) < 1)
    throw UsageError(fmt::format("{} {}: expected WIDTHxHEIGHT in pixels, e.g. 640x480", flag, text));
  return cv::Size(std::stoi(m[1]), std::stoi(m[2]));
}

// Refuses an existing output without --force, and an output folder that does not exist.
void check_output(const fs::path& out, bool force, const char* flag) {
  std::error_code ec;
  if (fs::exists(out, ec) && !force)
    throw Error(fmt::format("{} {} already exists (use --force to replace it)", flag, out.string()));
  const fs::path dir = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    throw Error(fmt::format("{} {}: folder {} does not exist", flag, out.string(), dir.string()));
}

void print_summary(const calib::StereoCalibration& c) {
  const calib::Rectification r = calib::rectify(c);
  fmt::print(
      "{}x{}, focal lengths {:.2f} / {:.2f} px, baseline {:.4f} (units of the board), rectified focal "
      "length {:.2f} px\n",
      c.image_size.width, c.image_size.height, c.K1.at<double>(0, 0), c.K2.at<double>(0, 0), r.baseline,
      r.focal_px);
}

struct ImportOptions {
  std::string intrinsics, extrinsics, image_size, out;
  bool force = false;
};

void run_import(const ImportOptions& o) {
  const fs::path out(o.out);
  check_output(out, o.force, "--out");
  const calib::StereoCalibration c =
      calib::load_opencv_calibration(o.intrinsics, o.extrinsics, parse_size(o.image_size, "--image-size"));
  print_summary(c);
  calib::save_calibration(c, out);
  fmt::print("wrote {}\n", o.out);
}

struct ExportOptions {
  std::string calib, out_dir;
  bool force = false;
};

void run_export(const ExportOptions& o) {
  const fs::path dir(o.out_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(fmt::format("--out-dir {}: no such folder", o.out_dir));
  const fs::path in = dir / "intrinsics.yml", ex = dir / "extrinsics.yml";
  check_output(in, o.force, "--out-dir");
  check_output(ex, o.force, "--out-dir");
  const calib::StereoCalibration c = calib::load_calibration_spec(o.calib);
  print_summary(c);
  calib::save_opencv_calibration(c, in, ex);
  fmt::print("wrote {} and {} (OpenCV's stereo_match reads them: -i={} -e={})\n", in.string(), ex.string(),
             in.string(), ex.string());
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
      "calibrate",
      "Calibrate the stereo rig (chessboard pairs) or the shading (black and white recordings); import or "
      "export OpenCV's stereo calibration files");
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

  auto im = std::make_shared<ImportOptions>();
  auto* import = cmd->add_subcommand("import",
                                     "Import OpenCV's stereo calibration (samples/cpp/stereo_calib.cpp's "
                                     "intrinsics.yml and extrinsics.yml) as a calib.yml");
  import->add_option("--intrinsics", im->intrinsics, "OpenCV's intrinsics.yml (M1 D1 M2 D2)")->required();
  import
      ->add_option("--extrinsics", im->extrinsics,
                   "OpenCV's extrinsics.yml (R T; R1 R2 P1 P2 Q are not read)")
      ->required();
  import->add_option("--image-size", im->image_size,
                     "WIDTHxHEIGHT of the images it was made from (OpenCV's files do not say; needed unless "
                     "intrinsics.yml has image_size)");
  import->add_option("--out", im->out, "calib.yml to write")->required();
  import->add_flag("--force", im->force, "Replace --out if it exists");
  import->callback([im] { run_import(*im);
});
import->footer(
    "track, train, background and calibrate check also take the pair directly, the image size then\n"
    "from the frames: --calib intrinsics.yml,extrinsics.yml");

auto ex = std::make_shared<ExportOptions>();
auto* exp =
    cmd->add_subcommand("export",
                        "Write a calibration as OpenCV's intrinsics.yml and extrinsics.yml, which its "
                        "stereo_match sample (and anything reading those names) reads");
exp->add_option("--calib", ex->calib, "The calibration (calib.yml)")->required();
exp->add_option("--out-dir", ex->out_dir, "Folder for intrinsics.yml and extrinsics.yml")->required();
exp->add_flag("--force", ex->force, "Replace them if they exist");
exp->callback([ex] { run_export(*ex); });

auto sh = std::make_shared<ShadingOptions>();
auto* shading = cmd->add_subcommand("shading",
                                    "Shading calibration (thesis 4.2.3): per camera BLACK and WHITE, "
                                    "each a 3x3 median of every frame, then their average");
shading->add_option("--black", sh->black, "Recording (or any source) of the covered lenses")->required();
shading->add_option("--white", sh->white, "Recording (or any source) of a flat matte board filling the view")
    ->required();
shading
    ->add_option("--out", sh->out,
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
}  // namespace

const CommandRegistration kCalibrateRegistration{30, add_calibrate_command};

}  // namespace headtrack::app
}  // namespace headtrack::app
