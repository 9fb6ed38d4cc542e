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
#include "io/image_input.hpp"
#include "io/limits.hpp"
#include "io/strict_number.hpp"
#include "io/text_input.hpp"
#include "track/pose_csv.hpp"

namespace headtrack::eval {

namespace fs = std::filesystem;

namespace {

constexpr const char* kTruthColumns =
    "frame,time_s,person,name,visible,x_mm,y_mm,z_mm,left_x,left_y,right_x,right_y,face_w,face_h,disparity,"
    "visible_left,visible_right,fraction_left,fraction_right";

// Every value of truth.csv is a coordinate, a size or a time of a real scene: finite and within
// +-10^7 (mm, pixels, seconds).
constexpr double kMaxMagnitude = 1e7;

double number(std::string_view s, const std::string& column, const std::string& where) {
  const auto v = io::parse_real(s);
  if (!v || std::abs(*v) > kMaxMagnitude) {
    throw io::InputError(fmt::format("{}: column {}: '{}' is not a number (finite, at most 1e7)", where,
                                     column, std::string(s.substr(0, 40))));
  }
  return *v;
}

int64_t integer(std::string_view s, const std::string& column, const std::string& where) {
  const auto v = io::parse_integer(s);
  if (!v) {
    throw io::InputError(
        fmt::format("{}: column {}: '{}' is not an integer", where, column, std::string(s.substr(0, 40))));
  }
  return *v;
}

bool flag(std::string_view s, const std::string& column, const std::string& where) {
  const auto v = io::parse_flag(s);
  if (!v) {
    throw io::InputError(
        fmt::format("{}: column {}: '{}' is not 0 or 1", where, column, std::string(s.substr(0, 40))));
  }
  return *v;
}

// "# rig: 320x240, f = 523.2 px, principal point (159.5, 119.5), baseline 300 mm[, ...]"
std::optional<RigInfo> parse_rig(std::string_view line) {
  RigInfo r;
  auto take = [&](std::string_view literal) {
    if (line.substr(0, literal.size()) != literal) return false;
    line.remove_prefix(literal.size());
    return true;
  };
  auto value = [&](const char* stop, double& out) {
    const size_t end = line.find(stop);
    if (end == std::string_view::npos) return false;
    const auto v = io::parse_real(line.substr(0, end));
    if (!v) return false;
    out = *v;
    line.remove_prefix(end);
    return true;
  };
  double w = 0, h = 0;
  if (!take("# rig: ") || !value("x", w) || !take("x") || !value(",", h) || !take(", f = ") ||
      !value(" px", r.focal_px) || !take(" px, principal point (") || !value(",", r.cx) || !take(", ") ||
      !value(")", r.cy) || !take("), baseline ") || !value(" mm", r.baseline_mm)) {
    return std::nullopt;
  }
  if (w != std::floor(w) || h != std::floor(h) || w < 1 || h < 1 || w > 1e6 || h > 1e6) return std::nullopt;
  r.width = static_cast<int>(w);
  r.height = static_cast<int>(h);
  if (!(r.focal_px > 0 && r.focal_px < kMaxMagnitude && r.baseline_mm > 0 && r.baseline_mm < kMaxMagnitude &&
        std::abs(r.cx) < kMaxMagnitude && std::abs(r.cy) < kMaxMagnitude))
    return std::nullopt;
  return r;
}

}  // namespace

const TruthRow* Truth::person_row(int64_t frame, int person) const {
  const auto it = frames.find(frame);
  if (it == frames.end()) return nullptr;
  for (const TruthRow& r : it->second) {
    if (r.person == person) return &r;
  }
  return nullptr;
}

namespace {

Truth parse_truth(io::TextLines& in, const std::string& name) {
  Truth t;
  t.file = name;
  std::string line;
  bool rig = false, header = false;
  std::set<std::pair<int64_t, int>> seen;
  bool any_target = false;
  while (in.next(line)) {
    const std::string where = fmt::format("'{}' line {}", name, in.line_number());
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (line.rfind("# rig:", 0) == 0) {
        const auto r = parse_rig(line);
        if (!r)
          throw io::InputError(where +
                               ": malformed '# rig:' line (expected '# rig: WxH, f = F px, "
                               "principal point (CX, CY), baseline B mm', positive and finite)");
        io::check_frame_size(r->width, r->height, where + ": the rig's image size");
        t.rig = *r;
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
    const auto c = io::split_fields(line, ',');
    if (c.size() != 19)
      throw io::InputError(fmt::format("{}: expected 19 columns, found {}", where, c.size()));
    TruthRow r;
    r.line = in.line_number();
    r.frame = integer(c[0], "frame", where);
    r.time_s = number(c[1], "time_s", where);
    const int64_t person = integer(c[2], "person", where);
    r.name = std::string(c[3]);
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
    if (person < 1 || person > 254) throw io::InputError(where + ": person must be 1 to 254 (a label)");
    r.person = static_cast<int>(person);
    if (!(r.face_w > 0 && r.face_h > 0)) throw io::InputError(where + ": face_w and face_h must be positive");
    if (r.time_s < 0) throw io::InputError(where + ": negative time_s");
    if (!(r.fraction_left >= 0 && r.fraction_left <= 1 && r.fraction_right >= 0 && r.fraction_right <= 1))
      throw io::InputError(where + ": fraction_left and fraction_right must be within 0..1");
    if (r.visible != (r.visible_left && r.visible_right))
      throw io::InputError(where + ": visible must be visible_left and visible_right");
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

}  // namespace

Truth parse_truth_csv(std::istream& in, const std::string& name) {
  io::TextLines lines(in, name);
  return parse_truth(lines, name);
}

Truth read_truth_csv(const fs::path& path) {
  io::TextLines lines(path, "truth file");
  return parse_truth(lines, path.string());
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
    cv::Mat m = io::read_image(file, cv::IMREAD_UNCHANGED, "label map");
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
  f.poses = track::read_pose_csv(path, &f.lines, &f.users);
  if (f.poses.empty()) throw io::InputError("'" + f.file + "': no poses");
  // Several users at once: the first frame's run of rows sets how many rows every frame has.
  while (static_cast<size_t>(f.rows_per_frame) < f.poses.size() &&
         f.poses[static_cast<size_t>(f.rows_per_frame)].frame_id == f.poses.front().frame_id)
    ++f.rows_per_frame;
  // One frame's rows alone cannot tell tracks from a frame written twice: several rows a frame need a
  // file of several frames.
  if (f.rows_per_frame > 1 && f.poses.size() <= static_cast<size_t>(f.rows_per_frame))
    throw io::InputError(
        fmt::format("'{}' line {}: frame {} appears twice", f.file, f.lines[1], f.poses.front().frame_id));
  const auto n = static_cast<size_t>(f.rows_per_frame);
  std::set<int64_t> seen;
  for (size_t i = 0; i < f.poses.size(); ++i) {
    const int64_t id = f.poses[i].frame_id;
    const std::string where = fmt::format("'{}' line {}", f.file, f.lines[i]);
    if (truth.frames.count(id) == 0) {
      throw io::InputError(fmt::format(
          "{}: frame {} is not a frame of '{}' (a poses file of another recording?)", where, id, truth.file));
    }
    if (i % n == 0) {
      if (!seen.insert(id).second) throw io::InputError(fmt::format("{}: frame {} appears twice", where, id));
      continue;
    }
    if (id != f.poses[i - i % n].frame_id)
      throw io::InputError(
          fmt::format("{}: frame {} among frame {}'s rows: every frame has {} rows (one a track)", where, id,
                      f.poses[i - i % n].frame_id, n));
    for (size_t j = i - i % n; j < i; ++j)
      if (f.poses[i].user >= 0 && f.poses[j].user == f.poses[i].user)
        throw io::InputError(fmt::format("{}: frame {} names user '{}' twice", where, id,
                                         f.users.at(static_cast<size_t>(f.poses[i].user))));
  }
  if (f.poses.size() % n != 0)
    throw io::InputError(fmt::format("'{}': its last frame has fewer than {} rows", f.file, n));
  return f;
}

}  // namespace headtrack::eval
