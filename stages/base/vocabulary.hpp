// The words every stage shares: which camera of the pair, and which mode the tracker is in. One
// definition for all of stages/ (capture, stereo, the tracker, evaluation); the wire formats (the UDP
// packets, the latency log) have their own enums in engine/ and translate from these in one place each.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

namespace headtrack {

// One camera of the stereo pair. kLeft and kRight are 0 and 1, so a side indexes a pair's arrays;
// kNone: neither (no face located).
enum class Side : uint8_t { kLeft = 0, kRight = 1, kNone = 2 };

// Index 0 (left) or 1 (right) of a side that is not kNone.
constexpr int index_of(Side s) {
  return static_cast<int>(s);
}
// The other camera (kNone stays kNone).
constexpr Side other(Side s) {
  return s == Side::kLeft ? Side::kRight : s == Side::kRight ? Side::kLeft : Side::kNone;
}
const char* to_string(Side s);  // "left", "right", "none"
std::optional<Side> parse_side(std::string_view text);

// The tracker's mode (thesis 5.2): recognizing the user in the whole view, or tracking them in a
// predicted window.
enum class Mode : uint8_t { kRecognize = 0, kTrack = 1 };
const char* to_string(Mode m);  // "recognize", "track"
std::optional<Mode> parse_mode(std::string_view text);

}  // namespace headtrack
