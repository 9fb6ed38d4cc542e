#include "room/room.hpp"

#include <fmt/format.h>

#include <cmath>
#include <set>
#include <sstream>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/yaml_file.hpp"

namespace headtrack::room {

namespace fs = std::filesystem;

const RigPlacement* Room::find(const std::string& name) const {
  for (const auto& r : rigs)
    if (r.name == name) return &r;
  return nullptr;
}

namespace {

std::vector<double> numbers(const cv::FileNode& n, const std::string& where, size_t count) {
  if (!n.isSeq() || n.size() != count)
    throw io::InputError(fmt::format("{}: must be a list of {} numbers", where, count));
  std::vector<double> v;
  for (const auto& e : n) {
    if (!e.isReal() && !e.isInt())
      throw io::InputError(fmt::format("{}: must be a list of {} numbers", where, count));
    v.push_back(static_cast<double>(e));
    if (!std::isfinite(v.back())) throw io::InputError(where + ": a number is not finite");
  }
  return v;
}

}  // namespace

Room load_room(const fs::path& path) {
  const std::string file = path.string();
  if (!fs::is_regular_file(path)) throw io::InputError(file + ": no such room file");
  // The strict bounded reader of every headtrack YAML file (size, duplicate keys, OpenCV's parser hangs).
  const io::YamlFile yaml(path, "room");
  const cv::FileNode& fsr = yaml.root();
  const cv::FileNode rigs = fsr["rigs"];
  if (!rigs.isSeq() || rigs.size() == 0) throw io::InputError(file + ": no 'rigs' list");
  Room room;
  std::set<std::string> names, topics;
  int i = 0;
  for (const auto& n : rigs) {
    const std::string where = fmt::format("{}: rig {}", file, ++i);
    RigPlacement r;
    if (!n["name"].isString() || (r.name = static_cast<std::string>(n["name"])).empty())
      throw io::InputError(where + ": no name");
    if (!n["topic"].isString() || (r.topic = static_cast<std::string>(n["topic"])).empty())
      throw io::InputError(where + " (" + r.name + "): no topic");
    if (!names.insert(r.name).second) throw io::InputError(where + ": a second rig named " + r.name);
    if (!topics.insert(r.topic).second) throw io::InputError(where + ": a second rig on topic " + r.topic);
    if (!n["t_mm"].empty()) {
      const auto t = numbers(n["t_mm"], where + " (" + r.name + "): t_mm", 3);
      r.t_mm = {t[0], t[1], t[2]};
    }
    if (!n["R"].empty()) {
      const auto m = numbers(n["R"], where + " (" + r.name + "): R", 9);
      r.R = cv::Matx33d(m.data());
      const cv::Matx33d e = r.R * r.R.t() - cv::Matx33d::eye();
      double worst = 0;
      for (int k = 0; k < 9; ++k) worst = std::max(worst, std::abs(e.val[k]));
      if (worst > 1e-6 || cv::determinant(r.R) < 0)
        throw io::InputError(where + " (" + r.name + "): R is not a rotation (orthonormal, determinant +1)");
    }
    room.rigs.push_back(r);
  }
  return room;
}

void save_room(const fs::path& path, const Room& room) {
  std::ostringstream out;
  out.precision(17);
  out << "%YAML:1.0\n---\nrigs:\n";
  for (const auto& r : room.rigs) {
    out << "  - name: \"" << r.name << "\"\n    topic: \"" << r.topic << "\"\n";
    out << "    t_mm: [ " << r.t_mm[0] << ", " << r.t_mm[1] << ", " << r.t_mm[2] << " ]\n    R: [ ";
    for (int k = 0; k < 9; ++k) out << r.R.val[k] << (k < 8 ? ", " : " ]\n");
  }
  io::write_file_atomically(path, out.str());
}

}  // namespace headtrack::room
