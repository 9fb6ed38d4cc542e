// The two UDP packets headtrack sends for every frame, with their byte layouts and encode/decode.
// Every multi-byte field is little-endian whatever the host's byte order (encoded byte by byte).
//
// opentrack packet (opentrack's "UDP over network" input; 48 bytes, no header):
//   offset  size  field
//        0     8  x      double, cm
//        8     8  y      double, cm
//       16     8  z      double, cm
//       24     8  yaw    double, degrees (headtrack sends 0: it tracks position only)
//       32     8  pitch  double, degrees (0)
//       40     8  roll   double, degrees (0)
//
// headtrack packet, version 1 (88 bytes):
//   offset  size  field
//        0     4  magic          "HTRK" (0x48 0x54 0x52 0x4B)
//        4     2  version        uint16, 1
//        6     2  size           uint16, bytes in the packet (88 for version 1)
//        8     8  frame_id       int64
//       16     8  camera_ns      int64, the camera's timestamp of the frame
//       24     8  send_ns        int64, host steady clock (CLOCK_MONOTONIC) when the packet was sent
//       32     1  mode           uint8: 0 none, 1 recognize, 2 track (engine::Mode)
//       33     1  side           uint8: 0 none, 1 left, 2 right (the camera the head was tracked in)
//       34     1  flags          uint8: bit 0 = the position is valid (the head was found)
//       35     1  reserved       0
//       36     4  confidence     float, percent; 0 is a perfect match (SAD / (pixels * 255) * 100)
//       40    24  raw_mm         3 doubles x, y, z in mm, this frame's triangulated position
//       64    24  smoothed_mm    3 doubles x, y, z in mm, median of the last four positions
// A receiver accepts a packet whose version it knows and whose size is at least that version's size;
// later versions only append fields.
//
// Coordinates: the left rectified camera's frame (x right, y down, z forward, the origin at the left
// camera's centre); opentrack's x, y, z are the smoothed position in cm.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>

#include "base/vocabulary.hpp"
#include "engine/core/latency_record.hpp"

namespace headtrack::engine::output {

inline constexpr std::size_t kOpentrackPacketSize = 48;
inline constexpr std::size_t kHeadtrackPacketSize = 88;
inline constexpr std::array<uint8_t, 4> kHeadtrackMagic = {'H', 'T', 'R', 'K'};
inline constexpr uint16_t kHeadtrackVersion = 1;

// A packet that cannot be decoded: the message says why (size, magic, version).
class PacketError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OpentrackPose {
  double x_cm = 0, y_cm = 0, z_cm = 0;
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  bool operator==(const OpentrackPose&) const = default;
};

// The packet's own numbering of the tracked side (the wire format never changes with stages' enums).
enum class Side : uint8_t { none = 0, left = 1, right = 2 };
constexpr Side wire_side(headtrack::Side s) {
  return s == headtrack::Side::kLeft ? Side::left : s == headtrack::Side::kRight ? Side::right : Side::none;
}

struct Vec3 {
  double x = 0, y = 0, z = 0;
  bool operator==(const Vec3&) const = default;
};

struct HeadtrackPacket {
  int64_t frame_id = 0;
  int64_t camera_ns = 0;
  int64_t send_ns = 0;
  Mode mode = Mode::none;
  Side side = Side::none;
  bool valid = false;
  float confidence = 0;
  Vec3 raw_mm;
  Vec3 smoothed_mm;
  bool operator==(const HeadtrackPacket&) const = default;
};

using OpentrackBytes = std::array<uint8_t, kOpentrackPacketSize>;
using HeadtrackBytes = std::array<uint8_t, kHeadtrackPacketSize>;

OpentrackBytes encode_opentrack(const OpentrackPose& pose) noexcept;
// Throws PacketError unless the packet is exactly 48 bytes.
OpentrackPose decode_opentrack(std::span<const uint8_t> bytes);

HeadtrackBytes encode_headtrack(const HeadtrackPacket& packet) noexcept;
// Throws PacketError on a short packet, a wrong magic, an unknown version or an out-of-range mode/side.
HeadtrackPacket decode_headtrack(std::span<const uint8_t> bytes);

// The opentrack pose of a headtrack packet: the smoothed position in cm, no rotation.
OpentrackPose to_opentrack(const HeadtrackPacket& packet) noexcept;

}  // namespace headtrack::engine::output
