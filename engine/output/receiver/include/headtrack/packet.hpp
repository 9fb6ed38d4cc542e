// headtrack's UDP packets: their byte layout, and encoding and decoding. Part of the headtrack receiver
// library (find_package(headtrack) -> headtrack::receiver, or pkg-config headtrack); C++17, no
// dependency beyond the standard library. The headtrack program sends both packets for every frame
// (README.md, "UDP output").
//
// Every multi-byte field is little-endian whatever the host (encoded byte by byte). Doubles and floats
// are IEEE 754.
//
// opentrack packet (opentrack's "UDP over network" tracker input; 48 bytes, no header), in opentrack's
// own convention, as its camera trackers send it: TX to the right of the camera's image, TY up, TZ away
// from the camera (the left camera's rectified frame with y negated), in cm; yaw, pitch, roll in
// degrees (headtrack tracks position only: 0). Sent only for frames with a 3D position (opentrack keeps
// the last pose while the head is lost):
//   offset  size  field
//        0     8  x      double, cm, right
//        8     8  y      double, cm, up
//       16     8  z      double, cm, away from the camera
//       24     8  yaw    double, degrees (0)
//       32     8  pitch  double, degrees (0)
//       40     8  roll   double, degrees (0)
//
// headtrack packet, version 2 (124 bytes; version 1 was its first 88), in the camera's frame: the left
// camera's rectified frame, x right, y DOWN, z forward (away from the camera), origin at the left camera's
// optical centre, mm. Sent for every frame, found or not:
//   offset  size  field
//        0     4  magic          "HTRK" (0x48 0x54 0x52 0x4B)
//        4     2  version        uint16, 1
//        6     2  size           uint16, bytes in the packet (88 for version 1)
//        8     8  frame_id       int64, 0, 1, 2, ... in the source's order
//       16     8  camera_ns      int64, the camera's timestamp of the frame (its own clock)
//       24     8  send_ns        int64, the sender's CLOCK_MONOTONIC when the packet was sent
//       32     1  mode           uint8: 0 none, 1 recognize, 2 track
//       33     1  side           uint8: 0 none, 1 left, 2 right (the camera the head was tracked in)
//       34     1  flags          uint8: bit 0 = the position is valid (the head was found in 3D)
//       35     1  reserved       0
//       36     4  confidence     float, percent; 0 is a perfect match (SAD / (pixels * 255) * 100)
//       40    24  raw_mm         3 doubles x, y, z in mm, this frame's triangulated position
//       64    24  smoothed_mm    3 doubles x, y, z in mm, the median of the last positions (the output)
//   version 2 appends (track --user all or a list: the user database):
//       88     4  user           int32, the tracked user's index in the session's users (0 with one
//                                user), -1 when nobody is located
//       92    32  user_name      the tracked user's name (the profile's folder), UTF-8, zero-padded (a
//                                name of 32 bytes has no zero; a longer one is cut at 32), all zero
//                                when nobody is located
// Versioning: a later version only appends fields and raises `version` and `size`; a receiver accepts a
// packet whose version is at least the one it knows and whose size covers it, and reads the fields it
// knows. kLayout below is this table in code (the README's table is checked against it).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace headtrack::packet {

inline constexpr std::size_t kOpentrackSize = 48;
inline constexpr std::size_t kHeadtrackSize = 124;
inline constexpr std::size_t kHeadtrackSizeV1 = 88;  // a version 1 packet (no user)
inline constexpr std::size_t kUserNameSize = 32;
inline constexpr uint16_t kVersion = 2;
inline constexpr std::array<uint8_t, 4> kMagic = {'H', 'T', 'R', 'K'};

// One field of the headtrack packet.
struct Field {
  const char* name;
  std::size_t offset;
  std::size_t size;
};
inline constexpr Field kLayout[] = {
    {"magic", 0, 4},         {"version", 4, 2},   {"size", 6, 2},        {"frame_id", 8, 8},
    {"camera_ns", 16, 8},    {"send_ns", 24, 8},  {"mode", 32, 1},       {"side", 33, 1},
    {"flags", 34, 1},        {"reserved", 35, 1}, {"confidence", 36, 4}, {"raw_mm", 40, 24},
    {"smoothed_mm", 64, 24}, {"user", 88, 4},     {"user_name", 92, 32},
};

// A datagram that is not a headtrack packet this library can read; the message says why.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Mode : uint8_t { none = 0, recognize = 1, track = 2 };
enum class Side : uint8_t { none = 0, left = 1, right = 2 };

struct Vec3 {
  double x = 0, y = 0, z = 0;
  bool operator==(const Vec3& o) const { return x == o.x && y == o.y && z == o.z; }
};

// The headtrack packet (camera frame, mm).
struct Packet {
  int64_t frame_id = 0;
  int64_t camera_ns = 0;
  int64_t send_ns = 0;
  Mode mode = Mode::none;
  Side side = Side::none;
  bool valid = false;
  float confidence = 0;
  Vec3 raw_mm;
  Vec3 smoothed_mm;
  int32_t user = -1;                               // version 2; -1 from a version 1 packet
  std::array<char, kUserNameSize> user_name = {};  // version 2, zero-padded; empty from version 1
  uint16_t version = kVersion;                     // as received (a later sender may send a higher one)
  // user_name as a string (up to its first zero).
  std::string name() const { return std::string(user_name.data(), strnlen(user_name.data(), kUserNameSize)); }
  bool operator==(const Packet& o) const {
    return frame_id == o.frame_id && camera_ns == o.camera_ns && send_ns == o.send_ns && mode == o.mode &&
           side == o.side && valid == o.valid && confidence == o.confidence && raw_mm == o.raw_mm &&
           smoothed_mm == o.smoothed_mm && user == o.user && user_name == o.user_name && version == o.version;
  }
};

// The opentrack packet (opentrack's convention: cm, y up).
struct OpentrackPose {
  double x_cm = 0, y_cm = 0, z_cm = 0;
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;
  bool operator==(const OpentrackPose& o) const {
    return x_cm == o.x_cm && y_cm == o.y_cm && z_cm == o.z_cm && yaw_deg == o.yaw_deg &&
           pitch_deg == o.pitch_deg && roll_deg == o.roll_deg;
  }
};

std::array<uint8_t, kHeadtrackSize> encode(const Packet& packet) noexcept;
// `name` as a packet's user_name: its first 32 bytes, zero-padded.
std::array<char, kUserNameSize> user_name(const std::string& name) noexcept;

// Throws Error on a short packet, a wrong magic, a version older than 1 or a size that does not cover
// it (88 bytes for version 1, 124 for version 2 and later), an unknown mode or side. A version 1 packet
// reads with user -1 and an empty name.
Packet decode(const void* data, std::size_t size);

std::array<uint8_t, kOpentrackSize> encode_opentrack(const OpentrackPose& pose) noexcept;
// Throws Error unless the datagram is exactly 48 bytes.
OpentrackPose decode_opentrack(const void* data, std::size_t size);

// The opentrack pose of a position in the camera's frame (mm, y down): x / 10, -y / 10, z / 10 cm,
// no rotation.
OpentrackPose opentrack_pose(const Vec3& camera_mm) noexcept;

}  // namespace headtrack::packet
