#include "eval/truth.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "io/frame_source.hpp"
#include "track/pose_csv.hpp"

namespace headtrack::eval {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTruthColumns =
    "frame,time_s,person,name,visible,x_mm,y_mm,z_mm,left_x,left_y,right_x,right_y,face_w,face_h,disparity,"
    "visible_left,visible_right,fraction_left,fraction_right";

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream s(line);
  while (std::getline(s, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double number(const std::string& s, const std::string& column, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) {
    throw io::InputError(fmt::format("{}: column {}: '{}' is not a number", where, column, s));
  }
  return v;
}

int64_t integer(const std::string& s, const std::string& column, const std::string& where) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    throw io::InputError(fmt::format("{}: column {}: '{}' is not an integer", where, column, s));
  }
  return v;
}

bool flag(const std::string& s, const std::string& column, const std::string& where) {
  if (s == "0") return false;
  if (s == "1") return true;
  throw io::InputError(fmt::format("{}: column {}: '{}' is not 0 or 1", where, column, s));
}

}  // namespace

const TruthRow* Truth::target(int64_t frame) const {
  const auto it = frames.find(frame);
  if (it == frames.end()) return nullptr;
  for (const TruthRow& r : it->second) {
    if (r.person == 1) return &r;
  }
  return nullptr;
}

Truth parse_truth_csv(std::istream& in, const std::string& name) {
  Truth t;
  t.file = name;
  std::string line;
  int n = 0;
  bool rig = false, header = false;
  std::set<std::pair<int64_t, int>> seen;
  bool any_target = false;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = fmt::format("'{}' line {}", name, n);
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (line.rfind("# rig:", 0) == 0) {
        RigInfo r;
        if (std::sscanf(line.c_str(), "# rig: %dx%d, f = %lf px, principal point (%lf, %lf), baseline %lf mm",
                        &r.width, &r.height, &r.focal_px, &r.cx, &r.cy, &r.baseline_mm) != 6 ||
            r.width <= 0 || r.height <= 0 || r.focal_px <= 0 || r.baseline_mm <= 0) {
          throw io::InputError(where + ": malformed '# rig:' line");
        }
        t.rig = r;
        rig = true;
      }
      continue;
    }
    if (!header) {
      if (line != kTruthColumns) {
        throw io::InputError(where + ": expected the column header of headtrack simulate's truth.csv (" +
                             kTruthColumns + ")");
      }
      header = true;
      continue;
    }
    const auto c = split(line);
    if (c.size() != 19)
      throw io::InputError(fmt::format("{}: expected 19 columns, found {}", where, c.size()));
    TruthRow r;
    r.line = n;
    r.frame = integer(c[0], "frame", where);
    r.time_s = number(c[1], "time_s", where);
    r.person = static_cast<int>(integer(c[2], "person", where));
    r.name = c[3];
    r.visible = flag(c[4], "visible", where);
    r.position_mm = {number(c[5], "x_mm", where), number(c[6], "y_mm", where), number(c[7], "z_mm", where)};
    r.left = {number(c[8], "left_x", where), number(c[9], "left_y", where)};
    r.right = {number(c[10], "right_x", where), number(c[11], "right_y", where)};
    r.face_w = number(c[12], "face_w", where);
    r.face_h = number(c[13], "face_h", where);
    r.disparity = number(c[14], "disparity", where);
    r.visible_left = flag(c[15], "visible_left", where);
    r.visible_right = flag(c[16], "visible_right", where);
    r.fraction_left = number(c[17], "fraction_left", where);
    r.fraction_right = number(c[18], "fraction_right", where);
    if (r.frame < 0) throw io::InputError(where + ": negative frame");
    if (r.person < 1) throw io::InputError(where + ": person must be 1 or more");
    if (!seen.insert({r.frame, r.person}).second) {
      throw io::InputError(fmt::format("{}: frame {} person {} appears twice", where, r.frame, r.person));
    }
    any_target = any_target || r.person == 1;
    t.frames[r.frame].push_back(std::move(r));
  }
  if (!header)
    throw io::InputError("'" + name + "': no column header (is it a truth.csv of headtrack simulate?)");
  if (!rig)
    throw io::InputError("'" + name + "': no '# rig:' comment line (the rig is needed for the resolution)");
  if (!any_target) throw io::InputError("'" + name + "': no row of person 1 (the target user)");
  return t;
}

Truth read_truth_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw io::InputError("cannot read '" + path.string() + "'");
  return parse_truth_csv(in, path.string());
}

LabelMaps::LabelMaps(fs::path dir, cv::Size expected) : dir_(std::move(dir)), size_(expected) {
  for (const char* side : {"left", "right"}) {
    if (!fs::is_directory(dir_ / side)) {
      throw io::InputError(fmt::format("labels '{}': no folder {}/ (expected labels/left and labels/right)",
                                       dir_.string(), side));
    }
  }
}

int LabelMaps::label(int64_t frame, track::Side side, cv::Point pixel) {
  if (frame != cached_frame_ || side != cached_side_) {
    const fs::path file =
        dir_ / (side == track::Side::kRight ? "right" : "left") / fmt::format("{:06d}.png", frame);
    if (!fs::exists(file)) throw io::InputError(fmt::format("label map '{}' is missing", file.string()));
    cv::Mat m = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
    if (m.empty()) throw io::InputError(fmt::format("label map '{}' cannot be decoded", file.string()));
    if (m.type() != CV_8UC1)
      throw io::InputError(fmt::format("label map '{}' is not 8-bit single-channel", file.string()));
    if (m.size() != size_) {
      throw io::InputError(fmt::format("label map '{}' is {}x{}, the rig of the truth is {}x{}",
                                       file.string(), m.cols, m.rows, size_.width, size_.height));
    }
    cached_ = m;
    cached_frame_ = frame;
    cached_side_ = side;
  }
  if (pixel.x < 0 || pixel.y < 0 || pixel.x >= cached_.cols || pixel.y >= cached_.rows) return 0;
  return cached_.at<uint8_t>(pixel);
}

PoseFile read_poses_for(const fs::path& path, const Truth& truth) {
  PoseFile f;
  f.file = path.string();
  f.poses = track::read_pose_csv(path);
  // read_pose_csv skips empty lines; number the non-empty ones after the header the same way.
  std::ifstream in(path);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n > 1 && !line.empty()) f.lines.push_back(n);
  }
  if (f.lines.size() != f.poses.size()) {
    throw io::InputError("'" + f.file + "': changed while being read");
  }
  std::set<int64_t> seen;
  for (size_t i = 0; i < f.poses.size(); ++i) {
    const int64_t id = f.poses[i].frame_id;
    const std::string where = fmt::format("'{}' line {}", f.file, f.lines[i]);
    if (truth.frames.count(id) == 0) {
      throw io::InputError(fmt::format(
          "{}: frame {} is not a frame of '{}' (a poses file of another recording?)", where, id, truth.file));
    }
    if (!seen.insert(id).second) throw io::InputError(fmt::format("{}: frame {} appears twice", where, id));
  }
  if (f.poses.empty()) throw io::InputError("'" + f.file + "': no poses");
  return f;
}

}  // namespace headtrack::eval
