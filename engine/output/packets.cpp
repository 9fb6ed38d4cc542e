#include "engine/output/packets.hpp"

#include <bit>
#include <cstring>
#include <string>

namespace headtrack::engine::output {
namespace {

// Little-endian writers and readers, byte by byte, so the layout does not depend on the host.
template <typename U>
void put_le(uint8_t* p, U v) noexcept {
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    p[i] = static_cast<uint8_t>(v >> (8 * i));
  }
}
template <typename U>
U get_le(const uint8_t* p) noexcept {
  U v = 0;
  for (std::size_t i = 0; i < sizeof(U); ++i) {
    v = static_cast<U>(v | static_cast<U>(static_cast<U>(p[i]) << (8 * i)));
  }
  return v;
}

void put_f64(uint8_t* p, double v) noexcept {
  put_le(p, std::bit_cast<uint64_t>(v));
}
double get_f64(const uint8_t* p) noexcept {
  return std::bit_cast<double>(get_le<uint64_t>(p));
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

}  // namespace

OpentrackBytes encode_opentrack(const OpentrackPose& pose) noexcept {
  OpentrackBytes b{};
  const double values[6] = {pose.x_cm, pose.y_cm, pose.z_cm, pose.yaw_deg, pose.pitch_deg, pose.roll_deg};
  for (std::size_t i = 0; i < 6; ++i) {
    put_f64(b.data() + 8 * i, values[i]);
  }
  return b;
}

OpentrackPose decode_opentrack(std::span<const uint8_t> bytes) {
  if (bytes.size() != kOpentrackPacketSize) {
    throw PacketError("opentrack packet: " + std::to_string(bytes.size()) + " bytes, expected 48");
  }
  const uint8_t* p = bytes.data();
  return {get_f64(p), get_f64(p + 8), get_f64(p + 16), get_f64(p + 24), get_f64(p + 32), get_f64(p + 40)};
}

HeadtrackBytes encode_headtrack(const HeadtrackPacket& packet) noexcept {
  HeadtrackBytes b{};
  uint8_t* p = b.data();
  std::memcpy(p, kHeadtrackMagic.data(), 4);
  put_le<uint16_t>(p + 4, kHeadtrackVersion);
  put_le<uint16_t>(p + 6, static_cast<uint16_t>(kHeadtrackPacketSize));
  put_i64(p + 8, packet.frame_id);
  put_i64(p + 16, packet.camera_ns);
  put_i64(p + 24, packet.send_ns);
  p[32] = static_cast<uint8_t>(packet.mode);
  p[33] = static_cast<uint8_t>(packet.side);
  p[34] = packet.valid ? 1 : 0;
  p[35] = 0;
  put_le(p + 36, std::bit_cast<uint32_t>(packet.confidence));
  put_vec(p + 40, packet.raw_mm);
  put_vec(p + 64, packet.smoothed_mm);
  return b;
}

HeadtrackPacket decode_headtrack(std::span<const uint8_t> bytes) {
  if (bytes.size() < 8) {
    throw PacketError("headtrack packet: " + std::to_string(bytes.size()) +
                      " bytes, shorter than its header");
  }
  const uint8_t* p = bytes.data();
  if (std::memcmp(p, kHeadtrackMagic.data(), 4) != 0) {
    throw PacketError("headtrack packet: bad magic (not HTRK)");
  }
  const auto version = get_le<uint16_t>(p + 4);
  if (version != kHeadtrackVersion) {
    throw PacketError("headtrack packet: version " + std::to_string(version) + ", this build reads version " +
                      std::to_string(kHeadtrackVersion));
  }
  const auto size = get_le<uint16_t>(p + 6);
  if (size < kHeadtrackPacketSize || bytes.size() < kHeadtrackPacketSize || bytes.size() < size) {
    throw PacketError("headtrack packet: " + std::to_string(bytes.size()) + " bytes (header says " +
                      std::to_string(size) + "), version 1 needs 88");
  }
  if (p[32] > static_cast<uint8_t>(Mode::track)) {
    throw PacketError("headtrack packet: unknown mode " + std::to_string(p[32]));
  }
  if (p[33] > static_cast<uint8_t>(Side::right)) {
    throw PacketError("headtrack packet: unknown side " + std::to_string(p[33]));
  }
  HeadtrackPacket h;
  h.frame_id = get_i64(p + 8);
  h.camera_ns = get_i64(p + 16);
  h.send_ns = get_i64(p + 24);
  h.mode = static_cast<Mode>(p[32]);
  h.side = static_cast<Side>(p[33]);
  h.valid = (p[34] & 1) != 0;
  h.confidence = std::bit_cast<float>(get_le<uint32_t>(p + 36));
  h.raw_mm = get_vec(p + 40);
  h.smoothed_mm = get_vec(p + 64);
  return h;
}

OpentrackPose to_opentrack(const HeadtrackPacket& packet) noexcept {
  return {packet.smoothed_mm.x / 10.0, packet.smoothed_mm.y / 10.0, packet.smoothed_mm.z / 10.0, 0, 0, 0};
}

}  // namespace headtrack::engine::output
