#include "track/profile.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "net/bank_image.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;
namespace {

constexpr int kProfileVersion = 1;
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

template <typename T>
T read_field(const cv::FileNode& root, const char* key, const fs::path& file) {
  const cv::FileNode n = root[key];
  if (n.empty()) throw io::InputError(q(file) + ": missing field '" + key + "'");
  T value{};
  try {
    n >> value;
  } catch (const cv::Exception&) {
    throw io::InputError(q(file) + ": field '" + key + "' has the wrong type");
  }
  return value;
}

}  // namespace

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
    io::StagingFolder staging(profiles / p.user, /*overwrite=*/true);
    for (const auto* side : {"left", "right"}) {
      const CameraNets& nets = std::string(side) == "left" ? p.left : p.right;
      for (const BankFile& b : kBanks) {
        net::save_bank_image(staging.path() / (std::string(side) + "_" + b.name + ".png"), nets.*(b.bank));
      }
    }
    cv::FileStorage fsw((staging.path() / "profile.yml").string(), cv::FileStorage::WRITE);
    if (!fsw.isOpened()) throw io::InputError("cannot write " + q(staging.path() / "profile.yml"));
    fsw << "version" << kProfileVersion << "user" << p.user;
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
    fsw.release();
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
  if (!fs::is_directory(dir)) {
    throw io::InputError("no profile for user '" + user + "' in " + q(profiles) +
                         " (train one with headtrack train)");
  }
  if (!fs::exists(file)) throw io::InputError(q(file) + ": missing");
  cv::FileStorage fsr;
  try {
    fsr.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception&) {
    throw io::InputError(q(file) + ": not a valid YAML file");
  }
  if (!fsr.isOpened()) throw io::InputError(q(file) + ": cannot be read");
  const cv::FileNode root = fsr.root();
  const int version = read_field<int>(root, "version", file);
  if (version != kProfileVersion) {
    throw io::InputError(q(file) + ": profile version " + std::to_string(version) +
                         ", this headtrack reads " + std::to_string(kProfileVersion));
  }
  Profile p;
  p.user = read_field<std::string>(root, "user", file);
  if (p.user != user)
    throw io::InputError(q(file) + ": belongs to user '" + p.user + "', not '" + user + "'");
  p.face = {read_field<int>(root, "face_width", file), read_field<int>(root, "face_height", file)};
  if (p.face.width < 8 || p.face.height < 8 || p.face.width > 1024 || p.face.height > 1024) {
    throw io::InputError(q(file) + ": face size " + std::to_string(p.face.width) + "x" +
                         std::to_string(p.face.height) + " is not plausible");
  }
  p.rig.image_size = {read_field<int>(root, "image_width", file),
                      read_field<int>(root, "image_height", file)};
  p.rig.focal_px = read_field<double>(root, "focal_px", file);
  p.rig.baseline_mm = read_field<double>(root, "baseline_mm", file);
  p.trained_at = read_field<std::string>(root, "trained_at", file);
  p.trained_from = read_field<std::string>(root, "trained_from", file);
  p.training_frames = read_field<int>(root, "training_frames", file);
  p.training_seconds = read_field<double>(root, "training_seconds", file);
  p.first_left = read_field<cv::Point>(root, "first_left", file);
  p.first_right = read_field<cv::Point>(root, "first_right", file);
  p.corrections = read_field<int>(root, "corrections", file);
  p.recognizer_confidence_median = read_field<double>(root, "recognizer_confidence_median", file);
  p.recognizer_confidence_max = read_field<double>(root, "recognizer_confidence_max", file);
  p.detector_confidence_median = read_field<double>(root, "detector_confidence_median", file);
  p.detector_confidence_max = read_field<double>(root, "detector_confidence_max", file);
  if (rig && !p.rig.matches(*rig)) {
    throw io::InputError(q(file) + ": trained on another rig (" + p.rig.describe() + "), this input is " +
                         rig->describe() + ": train the user again on this rig");
  }
  const cv::FileNode banks = root["banks"];
  if (!banks.isMap()) throw io::InputError(q(file) + ": missing field 'banks'");
  for (const auto* side : {"left", "right"}) {
    CameraNets& nets = std::string(side) == "left" ? p.left : p.right;
    for (const BankFile& b : kBanks) {
      const int count = read_field<int>(banks, b.name, file);
      if (count < 1 || static_cast<size_t>(count) > b.count) {
        throw io::InputError(q(file) + ": banks." + b.name + " = " + std::to_string(count) +
                             " is outside [1, " + std::to_string(b.count) + "]");
      }
      nets.*(b.bank) = net::load_bank_image(dir / (std::string(side) + "_" + b.name + ".png"), p.face.width,
                                            p.face.height, static_cast<size_t>(count));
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
    if (!cv::imwrite((staging.path() / name).string(), *img)) {
      throw io::InputError("cannot write " + q(staging.path() / name));
    }
  }
  cv::FileStorage fsw((staging.path() / "background.yml").string(), cv::FileStorage::WRITE);
  if (!fsw.isOpened()) throw io::InputError("cannot write " + q(staging.path() / "background.yml"));
  fsw << "image_width" << bg.left.cols << "image_height" << bg.left.rows << "frames" << bg.frames;
  fsw << "taken_at" << bg.taken_at << "taken_from" << bg.taken_from;
  fsw.release();
  staging.commit();
}

std::optional<Background> load_background(const fs::path& profiles, cv::Size image_size) {
  const fs::path dir = profiles / "background";
  if (!fs::exists(dir)) return std::nullopt;
  const fs::path file = dir / "background.yml";
  cv::FileStorage fsr;
  try {
    fsr.open(file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception&) {
    throw io::InputError(q(file) + ": not a valid YAML file");
  }
  if (!fsr.isOpened()) throw io::InputError(q(file) + ": missing or unreadable");
  Background bg;
  const cv::Size size(read_field<int>(fsr.root(), "image_width", file),
                      read_field<int>(fsr.root(), "image_height", file));
  bg.frames = read_field<int>(fsr.root(), "frames", file);
  bg.taken_at = read_field<std::string>(fsr.root(), "taken_at", file);
  bg.taken_from = read_field<std::string>(fsr.root(), "taken_from", file);
  if (size != image_size) {
    throw io::InputError(q(file) + ": background of " + std::to_string(size.width) + "x" +
                         std::to_string(size.height) + ", the input is " + std::to_string(image_size.width) +
                         "x" + std::to_string(image_size.height) +
                         ": take it again with headtrack background");
  }
  for (auto [name, img] : {std::pair{"left.png", &bg.left}, std::pair{"right.png", &bg.right}}) {
    *img = cv::imread((dir / name).string(), cv::IMREAD_UNCHANGED);
    if (img->empty() || img->type() != CV_8UC1 || img->size() != size) {
      throw io::InputError(q(dir / name) +
                           ": missing, unreadable or not an 8-bit image of the background's size");
    }
  }
  return bg;
}

}  // namespace headtrack::track
