#include "track/pose_csv.hpp"

#include <unistd.h>

#include <cstdio>
#include <sstream>

#include "io/frame_source.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;
namespace {

std::string num(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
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

std::string pose_csv_header() {
  return "frame_id,mode,side,located,valid,x_mm,y_mm,z_mm,raw_x_mm,raw_y_mm,raw_z_mm,confidence,"
         "centre_x,centre_y,window_w,window_h,disparity,level,stereo";
}

std::string pose_csv_row(const Pose& p) {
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
  return r;
}

PoseCsvWriter::PoseCsvWriter(fs::path path) : path_(std::move(path)) {
  const fs::path dir = path_.has_parent_path() ? path_.parent_path() : fs::path(".");
  if (!fs::is_directory(dir))
    throw io::InputError("cannot write '" + path_.string() + "': no folder " + dir.string());
  std::string name = ".";  // built by appends: GCC 12 warns falsely (-Wrestrict) on "." + string
  name += path_.filename().string();
  name += ".tmp.";
  name += std::to_string(::getpid());
  tmp_ = dir / name;
  out_.open(tmp_, std::ios::trunc);
  if (!out_) throw io::InputError("cannot write '" + tmp_.string() + "'");
  out_ << pose_csv_header() << '\n';
}

PoseCsvWriter::~PoseCsvWriter() {
  if (!finished_) {
    out_.close();
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void PoseCsvWriter::write(const Pose& p) {
  out_ << pose_csv_row(p) << '\n';
}

void PoseCsvWriter::finish() {
  out_.flush();
  if (!out_) throw io::InputError("cannot write '" + tmp_.string() + "' (disk full?)");
  out_.close();
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec)
    throw io::InputError("cannot move '" + tmp_.string() + "' to '" + path_.string() + "': " + ec.message());
  finished_ = true;
}

std::vector<Pose> read_pose_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw io::InputError("cannot read '" + path.string() + "'");
  std::string line;
  if (!std::getline(in, line) || line != pose_csv_header()) {
    throw io::InputError("'" + path.string() + "': line 1 is not the poses header of headtrack track");
  }
  std::vector<Pose> poses;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const auto c = split(line);
    auto bad = [&](const std::string& what) {
      return io::InputError("'" + path.string() + "' line " + std::to_string(n) + ": " + what);
    };
    if (c.size() != 19) throw bad("expected 19 columns, found " + std::to_string(c.size()));
    try {
      Pose p;
      p.frame_id = std::stoll(c[0]);
      if (c[1] == "track") {
        p.mode = Mode::kTrack;
      } else if (c[1] == "recognize") {
        p.mode = Mode::kRecognize;
      } else {
        throw bad("mode '" + c[1] + "'");
      }
      p.side = c[2] == "left" ? Side::kLeft : c[2] == "right" ? Side::kRight : Side::kNone;
      if (p.side == Side::kNone && c[2] != "none") throw bad("side '" + c[2] + "'");
      p.located = c[3] == "1";
      p.valid = c[4] == "1";
      if (p.valid) {
        p.smoothed_mm = {std::stod(c[5]), std::stod(c[6]), std::stod(c[7])};
        p.raw_mm = {std::stod(c[8]), std::stod(c[9]), std::stod(c[10])};
        p.disparity = std::stod(c[16]);
      }
      p.confidence = std::stod(c[11]);
      if (p.located) {
        p.centre = {std::stod(c[12]), std::stod(c[13])};
        p.window = {std::stoi(c[14]), std::stoi(c[15])};
      }
      p.level = std::stoi(c[17]);
      bool ok = true;
      p.stereo = parse_reject(c[18], ok);
      if (!ok) throw bad("stereo '" + c[18] + "'");
      poses.push_back(p);
    } catch (const std::logic_error&) {
      throw bad("a number is malformed");
    }
  }
  return poses;
}

}  // namespace headtrack::track
