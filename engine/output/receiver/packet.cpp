#include "headtrack/packet.hpp"

#include <algorithm>
#include <cstring>
#include <string>

namespace headtrack::packet {
namespace {

// Little-endian writers and readers, byte by byte, so the layout does not depend on the host.
template <typename U>
void put_le(uint8_t* p, U v) noexcept {
  for (std::size_t i = 0; i < sizeof(U); ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
template <typename U>
U get_le(const uint8_t* p) noexcept {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i)
    v = static_cast<U>(v | static_cast<U>(static_cast<U>(p[i]) << (8 * i)));
  return v;
}
template <typename To, typename From>
To bits(From v) noexcept {  // std::bit_cast, in C++17
  static_assert(sizeof(To) == sizeof(From));
  To t;
  std::memcpy(&t, &v, sizeof t);
  return t;
}

void put_f64(uint8_t* p, double v) noexcept {
  put_le(p, bits<uint64_t>(v));
}
double get_f64(const uint8_t* p) noexcept {
  return bits<double>(get_le<uint64_t>(p));
}
void put_i64(uint8_t* p, int64_t v) noexcept {
  put_le(p, static_cast<uint64_t>(v));
}
int64_t get_i64(const uint8_t* p) noexcept {
  return static_cast<int64_t>(get_le<uint64_t>(p));
}
void put_vec(uint8_t* p, const Vec3& v) noexcept {
  put_f64(p, v.x);
  put_f64(p + 8, v.y);
  put_f64(p + 16, v.z);
}
Vec3 get_vec(const uint8_t* p) noexcept {
  return {get_f64(p), get_f64(p + 8), get_f64(p + 16)};
}

// Offsets by name from kLayout, so the code cannot drift from the table.
constexpr std::size_t at(const char* name) {
  for (const Field& f : kLayout) {
    const char* a = f.name;
    const char* b = name;
    while (*a != '\0' && *a == *b) ++a, ++b;
    if (*a == *b) return f.offset;
  }
  throw std::logic_error("no such field");
}

// Evaluated at compile time: a name missing from kLayout does not compile.
constexpr std::size_t kAtMagic = at("magic");
constexpr std::size_t kAtVersion = at("version");
constexpr std::size_t kAtSize = at("size");
constexpr std::size_t kAtFrameId = at("frame_id");
constexpr std::size_t kAtCameraNs = at("camera_ns");
constexpr std::size_t kAtSendNs = at("send_ns");
constexpr std::size_t kAtMode = at("mode");
constexpr std::size_t kAtSide = at("side");
constexpr std::size_t kAtFlags = at("flags");
constexpr std::size_t kAtReserved = at("reserved");
constexpr std::size_t kAtConfidence = at("confidence");
constexpr std::size_t kAtRawMm = at("raw_mm");
constexpr std::size_t kAtSmoothedMm = at("smoothed_mm");
constexpr std::size_t kAtUser = at("user");
constexpr std::size_t kAtUserName = at("user_name");
static_assert(kAtUser == kHeadtrackSizeV1 && kAtUserName + kUserNameSize == kHeadtrackSize);

}  // namespace

std::array<uint8_t, kHeadtrackSize> encode(const Packet& packet) noexcept {
  std::array<uint8_t, kHeadtrackSize> b{};
  uint8_t* p = b.data();
  std::memcpy(p + kAtMagic, kMagic.data(), kMagic.size());
  put_le<uint16_t>(p + kAtVersion, kVersion);
  put_le<uint16_t>(p + kAtSize, static_cast<uint16_t>(kHeadtrackSize));
  put_i64(p + kAtFrameId, packet.frame_id);
  put_i64(p + kAtCameraNs, packet.camera_ns);
  put_i64(p + kAtSendNs, packet.send_ns);
  p[kAtMode] = static_cast<uint8_t>(packet.mode);
  p[kAtSide] = static_cast<uint8_t>(packet.side);
  p[kAtFlags] = packet.valid ? 1 : 0;
  p[kAtReserved] = 0;
  put_le(p + kAtConfidence, bits<uint32_t>(packet.confidence));
  put_vec(p + kAtRawMm, packet.raw_mm);
  put_vec(p + kAtSmoothedMm, packet.smoothed_mm);
  put_le(p + kAtUser, static_cast<uint32_t>(packet.user));
  std::memcpy(p + kAtUserName, packet.user_name.data(), kUserNameSize);
  return b;
}

std::array<char, kUserNameSize> user_name(const std::string& name) noexcept {
  std::array<char, kUserNameSize> n{};
  std::memcpy(n.data(), name.data(), std::min(name.size(), kUserNameSize));
  return n;
}

Packet decode(const void* data, std::size_t size) {
  const auto* p = static_cast<const uint8_t*>(data);
  if (size < 8) throw Error("headtrack packet: " + std::to_string(size) + " bytes, shorter than its header");
  if (std::memcmp(p + kAtMagic, kMagic.data(), kMagic.size()) != 0)
    throw Error("headtrack packet: bad magic (not HTRK)");
  const auto version = get_le<uint16_t>(p + kAtVersion);
  if (version < 1) throw Error("headtrack packet: version " + std::to_string(version) + " does not exist");
  const auto declared = get_le<uint16_t>(p + kAtSize);
  const std::size_t needs = version == 1 ? kHeadtrackSizeV1 : kHeadtrackSize;
  if (declared < needs || size < declared)
    throw Error("headtrack packet: " + std::to_string(size) + " bytes (header says " +
                std::to_string(declared) + "), version " + std::to_string(version) + " needs " +
                std::to_string(needs));
  const uint8_t mode = p[kAtMode], side = p[kAtSide];
  if (mode > static_cast<uint8_t>(Mode::track))
    throw Error("headtrack packet: unknown mode " + std::to_string(mode));
  if (side > static_cast<uint8_t>(Side::right))
    throw Error("headtrack packet: unknown side " + std::to_string(side));
  Packet h;
  h.version = version;
  h.frame_id = get_i64(p + kAtFrameId);
  h.camera_ns = get_i64(p + kAtCameraNs);
  h.send_ns = get_i64(p + kAtSendNs);
  h.mode = static_cast<Mode>(mode);
  h.side = static_cast<Side>(side);
  h.valid = (p[kAtFlags] & 1) != 0;
  h.confidence = bits<float>(get_le<uint32_t>(p + kAtConfidence));
  h.raw_mm = get_vec(p + kAtRawMm);
  h.smoothed_mm = get_vec(p + kAtSmoothedMm);
  if (version >= 2) {
    h.user = static_cast<int32_t>(get_le<uint32_t>(p + kAtUser));
    std::memcpy(h.user_name.data(), p + kAtUserName, kUserNameSize);
  }
  return h;
}

std::array<uint8_t, kOpentrackSize> encode_opentrack(const OpentrackPose& pose) noexcept {
  std::array<uint8_t, kOpentrackSize> b{};
  const double values[6] = {pose.x_cm, pose.y_cm, pose.z_cm, pose.yaw_deg, pose.pitch_deg, pose.roll_deg};
  for (std::size_t i = 0; i < 6; ++i) put_f64(b.data() + 8 * i, values[i]);
  return b;
}

OpentrackPose decode_opentrack(const void* data, std::size_t size) {
  if (size != kOpentrackSize)
    throw Error("opentrack packet: " + std::to_string(size) + " bytes, expected 48");
  const auto* p = static_cast<const uint8_t*>(data);
  return {get_f64(p), get_f64(p + 8), get_f64(p + 16), get_f64(p + 24), get_f64(p + 32), get_f64(p + 40)};
}

OpentrackPose opentrack_pose(const Vec3& mm) noexcept {
  return {mm.x / 10.0, -mm.y / 10.0, mm.z / 10.0, 0, 0, 0};
}

}  // namespace headtrack::packet
