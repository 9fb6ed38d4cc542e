// The two UDP packets headtrack sends for every frame. Their byte layouts, encoding and decoding are the
// receiver library's (engine/output/receiver/include/headtrack/packet.hpp: the one place they are
// specified, versioned); this header names them for the engine and holds the engine's side of the
// conventions: the opentrack packet is opentrack's frame (cm, y up), the headtrack packet the camera's
// (mm, y down).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "base/vocabulary.hpp"
#include "engine/core/latency_record.hpp"
#include "headtrack/packet.hpp"

namespace headtrack::engine::output {

inline constexpr std::size_t kOpentrackPacketSize = packet::kOpentrackSize;
inline constexpr std::size_t kHeadtrackPacketSize = packet::kHeadtrackSize;
inline constexpr uint16_t kHeadtrackVersion = packet::kVersion;

using PacketError = packet::Error;
using OpentrackPose = packet::OpentrackPose;
using HeadtrackPacket = packet::Packet;
using Side = packet::Side;
using Vec3 = packet::Vec3;
using OpentrackBytes = std::array<uint8_t, kOpentrackPacketSize>;
using HeadtrackBytes = std::array<uint8_t, kHeadtrackPacketSize>;

// The packet's mode of the latency record's mode for a frame (the same three values), and its side of
// the tracker's.
packet::Mode packet_mode(Mode mode) noexcept;
constexpr Side wire_side(headtrack::Side s) {
  return s == headtrack::Side::kLeft ? Side::left : s == headtrack::Side::kRight ? Side::right : Side::none;
}

using packet::encode_opentrack;
// Throws PacketError unless the packet is exactly 48 bytes.
inline OpentrackPose decode_opentrack(std::span<const uint8_t> bytes) {
  return packet::decode_opentrack(bytes.data(), bytes.size());
}
inline HeadtrackBytes encode_headtrack(const HeadtrackPacket& p) noexcept {
  return packet::encode(p);
}
// Throws PacketError on a short packet, a wrong magic, a bad version or size, an unknown mode or side.
inline HeadtrackPacket decode_headtrack(std::span<const uint8_t> bytes) {
  return packet::decode(bytes.data(), bytes.size());
}

// The opentrack pose of a headtrack packet: the smoothed position in opentrack's convention (x right,
// y up, z away from the camera, cm; no rotation).
inline OpentrackPose to_opentrack(const HeadtrackPacket& p) noexcept {
  return packet::opentrack_pose(p.smoothed_mm);
}

}  // namespace headtrack::engine::output
