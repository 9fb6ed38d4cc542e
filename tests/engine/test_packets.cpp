#include "engine/output/packets.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

namespace headtrack::engine::output {
namespace {

TEST(OpentrackPacket, SixLittleEndianDoubles) {
  const OpentrackPose pose{1.0, -2.5, 60.0, 0, 0, 0};
  const auto b = encode_opentrack(pose);
  ASSERT_EQ(b.size(), 48u);
  // 1.0 = 0x3FF0000000000000, least significant byte first.
  const uint8_t one[8] = {0, 0, 0, 0, 0, 0, 0xF0, 0x3F};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(b[i], one[i]) << "byte " << i;
  }
  // -2.5 = 0xC004000000000000
  EXPECT_EQ(b[15], 0xC0);
  EXPECT_EQ(b[14], 0x04);
  for (int i = 24; i < 48; ++i) {
    EXPECT_EQ(b[i], 0) << "yaw, pitch, roll are 0";
  }
  EXPECT_EQ(decode_opentrack(b), pose);
}

TEST(OpentrackPacket, WrongSizeIsRejected) {
  const std::vector<uint8_t> short_packet(40, 0);
  EXPECT_THROW(decode_opentrack(short_packet), PacketError);
}

HeadtrackPacket sample() {
  HeadtrackPacket p;
  p.frame_id = 0x0102030405060708;
  p.camera_ns = -5;
  p.send_ns = 123456789;
  p.mode = packet::Mode::track;
  p.side = Side::right;
  p.valid = true;
  p.confidence = 3.25f;
  p.raw_mm = {10.5, -20.25, 600};
  p.smoothed_mm = {11, -21, 601.5};
  return p;
}

TEST(HeadtrackPacket, LayoutMatchesTheHeader) {
  const auto b = encode_headtrack(sample());
  ASSERT_EQ(b.size(), 124u);
  EXPECT_EQ(b[0], 'H');
  EXPECT_EQ(b[1], 'T');
  EXPECT_EQ(b[2], 'R');
  EXPECT_EQ(b[3], 'K');
  EXPECT_EQ(b[4], 2);  // version, little-endian
  EXPECT_EQ(b[5], 0);
  EXPECT_EQ(b[6], 124);  // size
  EXPECT_EQ(b[7], 0);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(b[8 + i], 8 - i) << "frame id byte " << i;
  }
  EXPECT_EQ(b[16], 0xFB);  // -5 in two's complement
  EXPECT_EQ(b[23], 0xFF);
  EXPECT_EQ(b[32], 2);  // track
  EXPECT_EQ(b[33], 2);  // right
  EXPECT_EQ(b[34], 1);  // valid
  EXPECT_EQ(b[35], 0);
  // 3.25f = 0x40500000
  EXPECT_EQ(b[36], 0x00);
  EXPECT_EQ(b[38], 0x50);
  EXPECT_EQ(b[39], 0x40);
  // raw z = 600.0 = 0x4082C00000000000 at 40 + 16
  EXPECT_EQ(b[63], 0x40);
  EXPECT_EQ(b[62], 0x82);
  EXPECT_EQ(b[61], 0xC0);
}

// Every field read back at the offset packets.hpp documents, by this test's own little-endian reader
// (not the project's decoder, which could share a mistake with the encoder). Each field holds a value
// whose bytes are all different, so a field at a wrong offset or of a wrong width cannot match.
template <typename T>
T read_le(const uint8_t* p) {
  using U =
      std::conditional_t<sizeof(T) == 8, uint64_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint16_t>>;
  U u = 0;
  for (size_t i = 0; i < sizeof(T); ++i) u |= static_cast<U>(static_cast<U>(p[i]) << (8 * i));
  T v;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

TEST(HeadtrackPacket, EveryFieldAtItsDocumentedOffset) {
  HeadtrackPacket p;
  p.frame_id = 0x1112131415161718;
  p.camera_ns = -0x2122232425262728;
  p.send_ns = 0x3132333435363738;
  p.mode = packet::Mode::recognize;
  p.side = packet::Side::left;
  p.valid = true;
  p.confidence = 12.375f;
  p.raw_mm = {-101.0625, 202.125, 1303.25};
  p.smoothed_mm = {-104.5, 205.75, 1306.875};
  p.user = 0x41424344;
  p.user_name = packet::user_name("a-user-name-of-exactly-32-bytes!");
  const auto b = encode_headtrack(p);
  ASSERT_EQ(b.size(), 124u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "HTRK");
  EXPECT_EQ(read_le<uint16_t>(&b[4]), 2);
  EXPECT_EQ(read_le<uint16_t>(&b[6]), 124);
  EXPECT_EQ(read_le<int64_t>(&b[8]), p.frame_id);
  EXPECT_EQ(read_le<int64_t>(&b[16]), p.camera_ns);
  EXPECT_EQ(read_le<int64_t>(&b[24]), p.send_ns);
  EXPECT_EQ(b[32], 1);  // recognize
  EXPECT_EQ(b[33], 1);  // left
  EXPECT_EQ(b[34], 1);  // bit 0: valid
  EXPECT_EQ(b[35], 0);
  EXPECT_EQ(read_le<float>(&b[36]), p.confidence);
  EXPECT_EQ(read_le<double>(&b[40]), p.raw_mm.x);
  EXPECT_EQ(read_le<double>(&b[48]), p.raw_mm.y);
  EXPECT_EQ(read_le<double>(&b[56]), p.raw_mm.z);
  EXPECT_EQ(read_le<double>(&b[64]), p.smoothed_mm.x);
  EXPECT_EQ(read_le<double>(&b[72]), p.smoothed_mm.y);
  EXPECT_EQ(read_le<double>(&b[80]), p.smoothed_mm.z);
  EXPECT_EQ(read_le<int32_t>(&b[88]), p.user);
  EXPECT_EQ(std::string(b.begin() + 92, b.begin() + 124), "a-user-name-of-exactly-32-bytes!");
  p.valid = false;
  EXPECT_EQ(encode_headtrack(p)[34], 0);
}

TEST(OpentrackPacket, EveryFieldAtItsDocumentedOffset) {
  const OpentrackPose pose{-1.0625, 2.125, 63.25, 4.5, -5.75, 6.875};
  const auto b = encode_opentrack(pose);
  ASSERT_EQ(b.size(), 48u);
  const double want[6] = {pose.x_cm, pose.y_cm, pose.z_cm, pose.yaw_deg, pose.pitch_deg, pose.roll_deg};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(read_le<double>(&b[8 * i]), want[i]) << "field " << i;
}

void expect_error(std::vector<uint8_t> bytes, const std::string& what) {
  try {
    decode_headtrack(bytes);
    ADD_FAILURE() << "expected an error about " << what;
  } catch (const PacketError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(HeadtrackPacket, RoundTrips) {
  const auto p = sample();
  EXPECT_EQ(decode_headtrack(encode_headtrack(p)), p);
  HeadtrackPacket lost;
  lost.frame_id = 3;
  lost.mode = packet::Mode::recognize;
  EXPECT_EQ(decode_headtrack(encode_headtrack(lost)), lost);
  EXPECT_EQ(decode_headtrack(encode_headtrack(lost)).user, -1);
  auto named = sample();
  named.user = 2;
  named.user_name = packet::user_name("carol");
  EXPECT_EQ(decode_headtrack(encode_headtrack(named)).name(), "carol");
  EXPECT_EQ(packet::user_name(std::string(40, 'x')), packet::user_name(std::string(32, 'x')));  // cut at 32
}

// A version 1 packet (88 bytes, before the user fields; what an older sender sends) still reads, with
// no user.
TEST(HeadtrackPacket, VersionOneIsReadWithoutAUser) {
  auto named = sample();
  named.user = 1;
  named.user_name = packet::user_name("bob");
  const auto b = encode_headtrack(named);
  std::vector<uint8_t> v1(b.begin(), b.begin() + 88);
  v1[4] = 1;
  v1[6] = 88;
  const auto got = decode_headtrack(v1);
  auto want = sample();
  want.version = 1;
  EXPECT_EQ(got, want);
  EXPECT_EQ(got.user, -1);
  EXPECT_EQ(got.name(), "");
  v1[4] = 2;  // version 2 must cover the user fields
  expect_error(v1, "version 2 needs 124");
}

TEST(HeadtrackPacket, LongerPacketsAreRead) {
  auto b = encode_headtrack(sample());
  std::vector<uint8_t> longer(b.begin(), b.end());
  longer.resize(130, 0xAA);
  longer[6] = 130;
  EXPECT_EQ(decode_headtrack(longer), sample());
}

TEST(HeadtrackPacket, BadPacketsSayWhy) {
  const auto good = encode_headtrack(sample());
  const std::vector<uint8_t> g(good.begin(), good.end());
  expect_error(std::vector<uint8_t>(g.begin(), g.begin() + 4), "shorter than its header");
  expect_error(std::vector<uint8_t>(g.begin(), g.begin() + 60), "60 bytes");
  auto magic = g;
  magic[0] = 'X';
  expect_error(magic, "magic");
  auto version = g;
  version[4] = 0;
  expect_error(version, "version 0");
  auto declared = g;
  declared[6] = 100;  // a size that does not cover version 2
  expect_error(declared, "header says 100");
  auto mode = g;
  mode[32] = 9;
  expect_error(mode, "mode 9");
  auto side = g;
  side[33] = 3;
  expect_error(side, "side 3");
}

TEST(HeadtrackPacket, ALaterVersionIsReadForTheFieldsOfVersionTwo) {
  auto b = encode_headtrack(sample());
  std::vector<uint8_t> v3(b.begin(), b.end());
  v3.resize(132, 0x55);  // a later version appends fields
  v3[4] = 3;
  v3[6] = 132;
  auto want = sample();
  want.version = 3;
  EXPECT_EQ(decode_headtrack(v3), want);
}

TEST(HeadtrackPacket, OpentrackPoseIsTheSmoothedPositionInOpentracksConvention) {
  // The camera frame has y down; opentrack's trackers send y up (TY = -y), x and z as the camera's.
  const auto o = to_opentrack(sample());
  EXPECT_DOUBLE_EQ(o.x_cm, 1.1);
  EXPECT_DOUBLE_EQ(o.y_cm, 2.1);
  EXPECT_DOUBLE_EQ(o.z_cm, 60.15);
  EXPECT_EQ(o.yaw_deg, 0);
  EXPECT_EQ(o.pitch_deg, 0);
  EXPECT_EQ(o.roll_deg, 0);
  // A head above the camera's axis (negative camera y) is positive TY.
  EXPECT_GT(packet::opentrack_pose({0, -100, 600}).y_cm, 0);
}

std::string readme() {
  std::ifstream in(std::filesystem::path(HEADTRACK_SOURCE_DIR) / "README.md");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The packet is specified once, in packet.hpp (kLayout); README.md's table for users must say the same.
TEST(HeadtrackPacket, TheReadmeTableIsTheLayout) {
  const std::string text = readme();
  ASSERT_FALSE(text.empty());
  std::size_t covered = 0;
  for (const auto& f : packet::kLayout) {
    const std::regex row("\\| (\\d+) \\| (\\d+) \\| `" + std::string(f.name) + "` \\|");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(text, m, row)) << "README.md has no row for " << f.name;
    EXPECT_EQ(std::stoul(m[1].str()), f.offset) << f.name;
    EXPECT_EQ(std::stoul(m[2].str()), f.size) << f.name;
    EXPECT_EQ(f.offset, covered) << f.name << " follows the field before it";
    covered = f.offset + f.size;
  }
  EXPECT_EQ(covered, kHeadtrackPacketSize);
  EXPECT_NE(text.find("headtrack packet, version " + std::to_string(kHeadtrackVersion)), std::string::npos);
}

}  // namespace
}  // namespace headtrack::engine::output
