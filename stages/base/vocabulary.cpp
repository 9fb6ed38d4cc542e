#include "base/vocabulary.hpp"

namespace headtrack {

const char* to_string(Side s) {
  switch (s) {
    case Side::kLeft:
      return "left";
    case Side::kRight:
      return "right";
    case Side::kNone:
      break;
  }
  return "none";
}

std::optional<Side> parse_side(std::string_view text) {
  for (Side s : {Side::kLeft, Side::kRight, Side::kNone})
    if (text == to_string(s)) return s;
  return std::nullopt;
}

const char* to_string(Mode m) {
  return m == Mode::kTrack ? "track" : "recognize";
}

std::optional<Mode> parse_mode(std::string_view text) {
  for (Mode m : {Mode::kRecognize, Mode::kTrack})
    if (text == to_string(m)) return m;
  return std::nullopt;
}

}  // namespace headtrack
