// The scene vocabulary of the command line (`headtrack simulate`'s flags) for the common cases, turned
// into a Scene: the target user and their trajectory, other people, the background, the rig, the
// sensor. A scene file (scene.hpp) says the same in YAML; flags given with a file override it. The
// benchmarks and tests build their recordings through this too, so there is one grammar.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "io/frame_source.hpp"
#include "sim/scene.hpp"

namespace headtrack::sim {

// Every field is optional: what is left out keeps the scene file's value, or the default.
struct SceneFlags {
  std::filesystem::path scene;  // a scene file (YAML), or empty
  std::optional<int> frames;
  std::optional<uint64_t> seed;
  std::optional<std::string> size;  // WxH
  std::optional<double> baseline, hfov, fps;
  // video[:START], dummy, orl:S[/V], image:FILE[@x,y,w,h], none (default video)
  std::optional<std::string> target;
  // training (default), static, ruler-x|y|z|xyz, sweep-x|y|z, exit-x|y, csv:FILE
  std::optional<std::string> trajectory;
  std::optional<std::string> at;  // x,y,z mm: the trajectory's centre
  std::optional<int> others;      // other people (ORL faces) sweeping across the view
  // uniform[:GRAY], middlebury:NAME, plane:FILE[@Z_MM]
  std::optional<std::string> background;
  std::optional<double> noise, vignetting, gain_sigma, offset, offset_sigma, exposure_left, exposure_right,
      shutter;
  std::optional<std::string> shading_target;  // white|black
  std::optional<double> white_level;
};

// A flag's value that cannot be read or flags that do not go together (a usage error of the command
// line, which exits 2), as opposed to a file that is missing or malformed.
class FlagError : public io::InputError {
 public:
  using io::InputError::InputError;
};

// The scene the flags describe. `data`: the shared data folder (faces, videos, Middlebury; empty when
// there is none). Throws FlagError naming the flag (--target, --trajectory, ...) and what is wrong, or
// io::InputError with the scene file's own errors.
Scene build_scene(const SceneFlags& flags, const std::filesystem::path& data);

}  // namespace headtrack::sim
