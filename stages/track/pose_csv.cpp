#include "track/pose_csv.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>

#include "io/frame_source.hpp"
#include "io/strict_number.hpp"
#include "io/text_input.hpp"
#include "track/profile.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;
namespace {

std::string num(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

stereo::Reject parse_reject(const std::string& s, bool& ok) {
  for (stereo::Reject r : {stereo::Reject::None, stereo::Reject::OutsideImage, stereo::Reject::Flat,
                           stereo::Reject::RangeEdge, stereo::Reject::Ambiguous}) {
    if (s == (r == stereo::Reject::None ? "" : stereo::to_string(r))) return r;
  }
  ok = false;
  return stereo::Reject::None;
}

}  // namespace

// The header before the user column.
const char* const kHeaderWithoutUser =
    "frame_id,mode,side,located,valid,x_mm,y_mm,z_mm,raw_x_mm,raw_y_mm,raw_z_mm,confidence,"
    "centre_x,centre_y,window_w,window_h,disparity,level,stereo";

std::string pose_csv_header() {
  return std::string(kHeaderWithoutUser) + ",user";
}

std::string pose_csv_row(const Pose& p, std::string_view user) {
  std::string r = std::to_string(p.frame_id) + "," + to_string(p.mode) + "," + to_string(p.side) + "," +
                  (p.located ? "1" : "0") + "," + (p.valid ? "1" : "0") + ",";
  if (p.valid) {
    r += num(p.smoothed_mm.x, 2) + "," + num(p.smoothed_mm.y, 2) + "," + num(p.smoothed_mm.z, 2) + ",";
    r += num(p.raw_mm.x, 2) + "," + num(p.raw_mm.y, 2) + "," + num(p.raw_mm.z, 2) + ",";
  } else {
    r += ",,,,,,";
  }
  r += num(p.confidence, 3) + ",";
  if (p.located) {
    r += num(p.centre.x, 2) + "," + num(p.centre.y, 2) + "," + std::to_string(p.window.width) + "," +
         std::to_string(p.window.height) + ",";
  } else {
    r += ",,,,";
  }
  if (p.valid) r += num(p.disparity, 3);
  r += ',';
  r += std::to_string(p.level);
  r += ',';
  r += p.stereo == stereo::Reject::None ? "" : stereo::to_string(p.stereo);
  r += ',';
  if (p.located) r += user;
  return r;
}

PoseCsvWriter::PoseCsvWriter(fs::path path, std::vector<std::string> users)
    : path_(std::move(path)), out_(path_, "poses file"), users_(std::move(users)) {
  out_.write(pose_csv_header());
  out_.write("\n");
}

PoseCsvWriter::~PoseCsvWriter() = default;  // without finish(): the temporary file is removed

void PoseCsvWriter::write(const Pose& p) {
  const bool named = p.user >= 0 && static_cast<size_t>(p.user) < users_.size();
  row_ = pose_csv_row(p, named ? std::string_view(users_[static_cast<size_t>(p.user)]) : std::string_view());
  row_ += '\n';
  out_.write(row_);
}

void PoseCsvWriter::finish() {
  out_.commit();
  finished_ = true;
}

std::vector<Pose> read_pose_csv(const fs::path& path, std::vector<int>* lines,
                                std::vector<std::string>* users) {
  io::TextLines in(path, "poses file");
  std::string line;
  if (!in.next(line) || (line != pose_csv_header() && line != kHeaderWithoutUser)) {
    throw io::InputError("'" + path.string() + "': line 1 is not the poses header of headtrack track");
  }
  const size_t columns = line == kHeaderWithoutUser ? 19 : 20;
  std::vector<std::string> names;
  std::vector<Pose> poses;
  while (in.next(line)) {
    if (line.empty()) continue;
    const auto c = io::split_fields(line, ',');
    auto bad = [&](const std::string& what) {
      return io::InputError("'" + path.string() + "' line " + std::to_string(in.line_number()) + ": " + what);
    };
    if (c.size() != columns)
      throw bad("expected " + std::to_string(columns) + " columns, found " + std::to_string(c.size()));
    // Numbers as the writer writes them: finite, within +-10^7 (mm, pixels, percent); a field that the
    // row's flags say is empty must be empty, and one they say is there must be a number.
    auto real = [&](size_t i, const char* name, double lo = -1e7, double hi = 1e7) {
      const auto v = io::parse_real(c[i]);
      if (!v || *v < lo || *v > hi)
        throw bad(fmt::format("{} '{}' is not a number within [{:g}, {:g}]", name,
                              std::string(c[i].substr(0, 40)), lo, hi));
      return *v;
    };
    auto integer = [&](size_t i, const char* name, int64_t lo, int64_t hi) {
      const auto v = io::parse_integer(c[i]);
      if (!v || *v < lo || *v > hi)
        throw bad(fmt::format("{} '{}' is not an integer within [{}, {}]", name,
                              std::string(c[i].substr(0, 40)), lo, hi));
      return *v;
    };
    auto flag = [&](size_t i, const char* name) {
      const auto v = io::parse_flag(c[i]);
      if (!v) throw bad(fmt::format("{} '{}' is not 0 or 1", name, std::string(c[i].substr(0, 40))));
      return *v;
    };
    auto empty = [&](size_t from, size_t to, const char* why) {
      for (size_t i = from; i < to; ++i)
        if (!c[i].empty()) throw bad(fmt::format("column {} must be empty ({})", i + 1, why));
    };
    Pose p;
    p.frame_id = integer(0, "frame_id", 0, INT64_MAX);
    if (c[1] == "track") {
      p.mode = Mode::kTrack;
    } else if (c[1] == "recognize") {
      p.mode = Mode::kRecognize;
    } else {
      throw bad("mode '" + std::string(c[1].substr(0, 40)) + "' (track or recognize)");
    }
    p.side = c[2] == "left" ? Side::kLeft : c[2] == "right" ? Side::kRight : Side::kNone;
    if (p.side == Side::kNone && c[2] != "none") throw bad("side '" + std::string(c[2].substr(0, 40)) + "'");
    p.located = flag(3, "located");
    p.valid = flag(4, "valid");
    if (p.valid && !p.located) throw bad("valid without located");
    if (p.located == (p.side == Side::kNone))
      throw bad("side must be none exactly when the face is not located");
    if (p.valid) {
      p.smoothed_mm = {real(5, "x_mm"), real(6, "y_mm"), real(7, "z_mm")};
      p.raw_mm = {real(8, "raw_x_mm"), real(9, "raw_y_mm"), real(10, "raw_z_mm")};
      p.disparity = real(16, "disparity");
    } else {
      empty(5, 11, "no 3D position");
      empty(16, 17, "no 3D position");
    }
    p.confidence = real(11, "confidence", 0, 100);
    if (p.located) {
      p.centre = {real(12, "centre_x"), real(13, "centre_y")};
      p.window = {static_cast<int>(integer(14, "window_w", 1, 100000)),
                  static_cast<int>(integer(15, "window_h", 1, 100000))};
    } else {
      empty(12, 16, "not located");
    }
    p.level = static_cast<int>(integer(17, "level", -1, 16));
    bool ok = true;
    p.stereo = parse_reject(std::string(c[18]), ok);
    if (!ok) throw bad("stereo '" + std::string(c[18].substr(0, 40)) + "'");
    if (columns == 20 && !c[19].empty()) {
      const std::string name(c[19]);
      if (!p.located) throw bad("column 20 must be empty (not located)");
      if (!valid_user_name(name)) throw bad("user '" + name.substr(0, 40) + "' is not a user name");
      auto it = std::find(names.begin(), names.end(), name);
      if (it == names.end()) it = names.insert(names.end(), name);
      p.user = static_cast<int>(it - names.begin());
    }
    poses.push_back(p);
    if (lines != nullptr) lines->push_back(in.line_number());
  }
  if (users != nullptr) *users = std::move(names);
  return poses;
}

}  // namespace headtrack::track
