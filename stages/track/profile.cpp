#include "track/profile.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/image_input.hpp"
#include "io/limits.hpp"
#include "io/yaml_file.hpp"
#include "net/bank_image.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;
namespace {

// Version 1: one bank per camera. Version 2 (issue 17 item 4): several recognizer banks (extra_banks,
// bank_split, bank0_frames). A one-bank profile is still written as version 1, which every headtrack
// reads; version 2 is written only where it is needed, and a version 2 file must have its banks.
constexpr int kProfileVersion = 2;
constexpr size_t kRecognizerSize = 256;
constexpr size_t kDetectorSize = 64;
constexpr size_t kTrackerSize = 8;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

struct BankFile {
  const char* name;
  size_t count;
  net::SomBank CameraNets::*bank;
};
constexpr BankFile kBanks[] = {{"recognizer", kRecognizerSize, &CameraNets::recognizer},
                               {"detector", kDetectorSize, &CameraNets::detector},
                               {"tracker", kTrackerSize, &CameraNets::tracker}};

std::string bank_file(int bank, const char* side, const char* name) {
  return (bank == 0 ? std::string() : "bank" + std::to_string(bank) + "_") + side + "_" + name + ".png";
}

}  // namespace

const char* to_string(BankSplit s) {
  switch (s) {
    case BankSplit::kNone:
      return "none";
    case BankSplit::kTime:
      return "time";
    case BankSplit::kAppearance:
      return "appearance";
    case BankSplit::kSessions:
      return "sessions";
  }
  return "?";
}

BankSplit parse_bank_split(const std::string& text) {
  if (text == "time") return BankSplit::kTime;
  if (text == "appearance") return BankSplit::kAppearance;
  if (text == "sessions") return BankSplit::kSessions;
  throw std::invalid_argument("'" + text + "' is not a bank split (time, appearance or sessions)");
}

const CameraNets& Profile::nets(int bank, bool left_camera) const {
  if (bank == 0) return left_camera ? left : right;
  const ExtraBank& b = extra_banks.at(static_cast<size_t>(bank - 1));
  return left_camera ? b.left : b.right;
}

bool RigId::matches(const RigId& o) const {
  auto close = [](double a, double b) {
    return std::fabs(a - b) <= 0.005 * std::max(std::fabs(a), std::fabs(b));
  };
  return image_size == o.image_size && close(focal_px, o.focal_px) && close(baseline_mm, o.baseline_mm);
}

std::string RigId::describe() const {
  return std::to_string(image_size.width) + "x" + std::to_string(image_size.height) + ", focal " +
         std::to_string(focal_px) + " px, baseline " + std::to_string(baseline_mm) + " mm";
}

bool valid_user_name(const std::string& user) {
  if (user.empty() || user.size() > 64 || user[0] == '.') return false;
  for (char c : user) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) return false;
  }
  return true;
}

void save_profile(const fs::path& profiles, const Profile& p,
                  const std::function<void(const fs::path&)>& extra) {
  if (!valid_user_name(p.user)) throw io::InputError("user name '" + p.user + "' is not a valid folder name");
  std::error_code ec;
  fs::create_directories(profiles, ec);
  if (ec) throw io::InputError("cannot create profiles folder " + q(profiles) + ": " + ec.message());
  try {
    if (p.bank_count() > kMaxBanks)
      throw io::InputError("profile of '" + p.user + "': " + std::to_string(p.bank_count()) +
                           " recognizer banks, at most " + std::to_string(kMaxBanks));
    io::StagingFolder staging(profiles / p.user, /*overwrite=*/true);
    for (int k = 0; k < p.bank_count(); ++k) {
      for (const auto* side : {"left", "right"}) {
        const CameraNets& nets = p.nets(k, std::string(side) == "left");
        for (const BankFile& b : kBanks)
          net::save_bank_image(staging.path() / bank_file(k, side, b.name), nets.*(b.bank));
      }
    }
    cv::FileStorage fsw(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    fsw << "version" << (p.extra_banks.empty() ? 1 : kProfileVersion) << "user" << p.user;
    fsw << "face_width" << p.face.width << "face_height" << p.face.height;
    fsw << "image_width" << p.rig.image_size.width << "image_height" << p.rig.image_size.height;
    fsw << "focal_px" << p.rig.focal_px << "baseline_mm" << p.rig.baseline_mm;
    fsw << "trained_at" << p.trained_at << "trained_from" << p.trained_from;
    fsw << "training_frames" << p.training_frames << "training_seconds" << p.training_seconds;
    fsw << "first_left" << p.first_left << "first_right" << p.first_right << "corrections" << p.corrections;
    fsw << "recognizer_confidence_median" << p.recognizer_confidence_median;
    fsw << "recognizer_confidence_max" << p.recognizer_confidence_max;
    fsw << "detector_confidence_median" << p.detector_confidence_median;
    fsw << "detector_confidence_max" << p.detector_confidence_max;
    // The vector counts of the banks (the same for both cameras): 256/64/8 from 512 training frames,
    // fewer from a shorter training.
    fsw << "banks"
        << "{";
    for (const BankFile& b : kBanks) fsw << b.name << static_cast<int>((p.left.*(b.bank)).count());
    fsw << "}";
    if (!p.extra_banks.empty()) {
      // Version 2: how the session was parted, bank 0's frames, and each further bank's sizes and frames.
      fsw << "bank_split" << to_string(p.bank_split) << "bank0_frames" << p.bank0_frames;
      fsw << "extra_banks"
          << "[";
      for (const ExtraBank& e : p.extra_banks) {
        fsw << "{";
        for (const BankFile& b : kBanks) fsw << b.name << static_cast<int>((e.left.*(b.bank)).count());
        fsw << "frames" << e.frames << "trained_from" << e.trained_from << "}";
      }
      fsw << "]";
    }
    io::write_file_atomically(staging.path() / "profile.yml", fsw.releaseAndGetString());
    if (extra) extra(staging.path());
    staging.commit();
  } catch (const io::InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw io::InputError("cannot write profile " + q(profiles / p.user) + ": " + e.what());
  }
}

Profile load_profile(const fs::path& profiles, const std::string& user, const std::optional<RigId>& rig) {
  if (!valid_user_name(user)) throw io::InputError("user name '" + user + "' is not a valid folder name");
  const fs::path dir = profiles / user;
  const fs::path file = dir / "profile.yml";
  // A replace that a kill interrupted may have left the profile under a hidden name: put it back.
  io::recover_interrupted(dir);
  if (!fs::is_directory(dir)) {
    throw io::InputError("no profile for user '" + user + "' in " + q(profiles) +
                         " (train one with headtrack train)");
  }
  if (!fs::exists(file)) throw io::InputError(q(file) + ": missing");
  const io::YamlFile y(file, "profile");
  const cv::FileNode& root = y.root();
  const int64_t version = y.integer(root, "version", 0, INT32_MAX);
  if (version < 1 || version > kProfileVersion) {
    throw io::InputError(q(file) + ": profile version " + std::to_string(version) +
                         ", this headtrack reads versions 1 to " + std::to_string(kProfileVersion));
  }
  if (version == 1 && y.has(root, "extra_banks"))
    y.fail("'extra_banks' needs version 2 (several recognizer banks)");
  if (version == 2 && !y.has(root, "extra_banks"))
    y.fail("profile version 2 needs 'extra_banks' (the further recognizer banks)");
  Profile p;
  p.user = y.text(root, "user");
  if (p.user != user)
    throw io::InputError(q(file) + ": belongs to user '" + p.user + "', not '" + user + "'");
  p.face = {static_cast<int>(y.integer(root, "face_width", 8, 1024)),
            static_cast<int>(y.integer(root, "face_height", 8, 1024))};
  const int64_t iw = y.integer(root, "image_width", 1, INT32_MAX);
  const int64_t ih = y.integer(root, "image_height", 1, INT32_MAX);
  io::check_frame_size(iw, ih, q(file) + ": image_width x image_height");
  p.rig.image_size = {static_cast<int>(iw), static_cast<int>(ih)};
  p.rig.focal_px = y.real(root, "focal_px", 1e-3, 1e7);
  p.rig.baseline_mm = y.real(root, "baseline_mm", 1e-3, 1e7);
  p.trained_at = y.text(root, "trained_at");
  p.trained_from = y.text(root, "trained_from");
  p.training_frames = static_cast<int>(y.integer(root, "training_frames", 0, INT32_MAX));
  p.training_seconds = y.real(root, "training_seconds", 0, 1e9);
  p.first_left = y.point(root, "first_left", -1'000'000, 1'000'000);
  p.first_right = y.point(root, "first_right", -1'000'000, 1'000'000);
  p.corrections = static_cast<int>(y.integer(root, "corrections", 0, INT32_MAX));
  // Confidences are thesis percents: 0 is a perfect match, 100 the worst.
  p.recognizer_confidence_median = y.real(root, "recognizer_confidence_median", 0, 100);
  p.recognizer_confidence_max = y.real(root, "recognizer_confidence_max", 0, 100);
  p.detector_confidence_median = y.real(root, "detector_confidence_median", 0, 100);
  p.detector_confidence_max = y.real(root, "detector_confidence_max", 0, 100);
  if (rig && !p.rig.matches(*rig)) {
    throw io::InputError(q(file) + ": trained on another rig (" + p.rig.describe() + "), this input is " +
                         rig->describe() + ": train the user again on this rig");
  }
  const cv::FileNode banks = y.required(root, "banks");
  if (!banks.isMap()) y.fail("'banks' is not a map of the bank sizes");
  y.only(banks, {"recognizer", "detector", "tracker"}, "banks");
  y.only(root, {"version",
                "user",
                "face_width",
                "face_height",
                "image_width",
                "image_height",
                "focal_px",
                "baseline_mm",
                "trained_at",
                "trained_from",
                "training_frames",
                "training_seconds",
                "first_left",
                "first_right",
                "corrections",
                "recognizer_confidence_median",
                "recognizer_confidence_max",
                "detector_confidence_median",
                "detector_confidence_max",
                "banks",
                "bank_split",
                "bank0_frames",
                "extra_banks"});
  // The bank sizes of bank k (0: `banks`, else the k-th entry of extra_banks) and its images.
  const auto load_bank = [&](int k, const cv::FileNode& sizes, const std::string& where, CameraNets& l,
                             CameraNets& r) {
    for (const auto* side : {"left", "right"}) {
      CameraNets& nets = std::string(side) == "left" ? l : r;
      for (const BankFile& b : kBanks) {
        const auto count =
            static_cast<size_t>(y.integer(sizes, b.name, 1, static_cast<int64_t>(b.count), where));
        nets.*(b.bank) =
            net::load_bank_image(dir / bank_file(k, side, b.name), p.face.width, p.face.height, count);
      }
    }
  };
  load_bank(0, banks, "banks", p.left, p.right);
  p.bank0_frames = p.training_frames;
  if (version >= 2) {
    const std::string split = y.text(root, "bank_split");
    try {
      p.bank_split = parse_bank_split(split);
    } catch (const std::invalid_argument& e) {
      y.fail(std::string("'bank_split': ") + e.what());
    }
    p.bank0_frames = static_cast<int>(y.integer(root, "bank0_frames", 1, INT32_MAX));
    const cv::FileNode extra = y.required(root, "extra_banks");
    if (!extra.isSeq() || extra.size() < 1 || extra.size() > kMaxBanks - 1)
      y.fail("'extra_banks' is not a list of 1 to " + std::to_string(kMaxBanks - 1) + " banks");
    for (int k = 1; k <= static_cast<int>(extra.size()); ++k) {
      const cv::FileNode e = extra[k - 1];
      const std::string where = "extra_banks[" + std::to_string(k - 1) + "]";
      if (!e.isMap()) y.fail("'" + where + "' is not a map of the bank sizes");
      y.only(e, {"recognizer", "detector", "tracker", "frames", "trained_from"}, where);
      ExtraBank b;
      b.frames = static_cast<int>(y.integer(e, "frames", 1, INT32_MAX, where));
      b.trained_from = y.text(e, "trained_from", where);
      load_bank(k, e, where, b.left, b.right);
      p.extra_banks.push_back(std::move(b));
    }
  }
  return p;
}

void save_background(const fs::path& profiles, const Background& bg) {
  if (bg.left.type() != CV_8UC1 || bg.right.type() != CV_8UC1 || bg.left.size() != bg.right.size()) {
    throw std::invalid_argument("background: left and right must be 8-bit images of one size");
  }
  std::error_code ec;
  fs::create_directories(profiles, ec);
  if (ec) throw io::InputError("cannot create profiles folder " + q(profiles) + ": " + ec.message());
  io::StagingFolder staging(profiles / "background", /*overwrite=*/true);
  for (auto [name, img] : {std::pair{"left.png", &bg.left}, std::pair{"right.png", &bg.right}}) {
    std::vector<uchar> png;
    if (!cv::imencode(".png", *img, png)) throw io::InputError("cannot encode " + q(staging.path() / name));
    io::write_file_atomically(staging.path() / name,
                              std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  }
  cv::FileStorage fsw(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  fsw << "image_width" << bg.left.cols << "image_height" << bg.left.rows << "frames" << bg.frames;
  fsw << "taken_at" << bg.taken_at << "taken_from" << bg.taken_from;
  io::write_file_atomically(staging.path() / "background.yml", fsw.releaseAndGetString());
  staging.commit();
}

std::optional<Background> load_background(const fs::path& profiles, cv::Size image_size) {
  const fs::path dir = profiles / "background";
  io::recover_interrupted(dir);
  if (!fs::exists(dir)) return std::nullopt;
  const fs::path file = dir / "background.yml";
  if (!fs::exists(file)) throw io::InputError(q(file) + ": missing");
  const io::YamlFile y(file, "background description");
  const cv::FileNode& root = y.root();
  y.only(root, {"image_width", "image_height", "frames", "taken_at", "taken_from"});
  Background bg;
  const int64_t w = y.integer(root, "image_width", 1, INT32_MAX);
  const int64_t h = y.integer(root, "image_height", 1, INT32_MAX);
  io::check_frame_size(w, h, q(file));
  const cv::Size size(static_cast<int>(w), static_cast<int>(h));
  bg.frames = static_cast<int>(y.integer(root, "frames", 1, INT32_MAX));
  bg.taken_at = y.text(root, "taken_at");
  bg.taken_from = y.text(root, "taken_from");
  if (size != image_size) {
    throw io::InputError(q(file) + ": background of " + std::to_string(size.width) + "x" +
                         std::to_string(size.height) + ", the input is " + std::to_string(image_size.width) +
                         "x" + std::to_string(image_size.height) +
                         ": take it again with headtrack background");
  }
  for (auto [name, img] : {std::pair{"left.png", &bg.left}, std::pair{"right.png", &bg.right}}) {
    *img = io::read_image(dir / name, cv::IMREAD_UNCHANGED, "background image");
    if (img->type() != CV_8UC1 || img->size() != size) {
      throw io::InputError(q(dir / name) + ": not an 8-bit grayscale image of the background's size (" +
                           std::to_string(size.width) + "x" + std::to_string(size.height) + ")");
    }
  }
  return bg;
}

}  // namespace headtrack::track
