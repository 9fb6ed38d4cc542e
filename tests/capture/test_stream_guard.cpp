// The GigE Vision stream guard (capture/aravis/stream_guard.hpp) on a plain UDP socket on loopback: what
// the camera sends arrives; packets from another address or port, and the GVSP packets Aravis would
// misread (finding 1 of issue 14 among them), are dropped by the kernel and counted.
#include <arpa/inet.h>
#include <linux/filter.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#include "capture/aravis/stream_guard.hpp"

namespace headtrack::capture {
namespace {

using Bytes = std::vector<uint8_t>;

// A UDP socket bound to ip:port (port 0: any), or -1.
int udp_socket(const char* ip, uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  inet_pton(AF_INET, ip, &a.sin_addr);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    if (fd >= 0) ::close(fd);
    return -1;
  }
  return fd;
}

uint16_t port_of(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

// A GVSP packet (standard ids): status 0, block id, content type, 24-bit packet id, then `body`.
Bytes gvsp(uint16_t block, uint8_t format, uint32_t packet_id, const Bytes& body = {}) {
  Bytes p(8 + body.size(), 0);
  p[2] = static_cast<uint8_t>(block >> 8);
  p[3] = static_cast<uint8_t>(block);
  p[4] = format;
  p[5] = static_cast<uint8_t>(packet_id >> 16);
  p[6] = static_cast<uint8_t>(packet_id >> 8);
  p[7] = static_cast<uint8_t>(packet_id);
  std::copy(body.begin(), body.end(), p.begin() + 8);
  return p;
}
// A leader's body: flags, payload type, a timestamp, and image infos (Mono8 8x6).
Bytes leader_body(uint16_t payload_type) {
  Bytes b(4 + 8 + 4 * 5 + 4, 0);
  b[2] = static_cast<uint8_t>(payload_type >> 8);
  b[3] = static_cast<uint8_t>(payload_type);
  return b;
}

struct Guarded : ::testing::Test {
  void SetUp() override {
    rx = udp_socket("127.0.0.1", 0);
    camera = udp_socket("127.0.0.1", 0);
    ASSERT_GE(rx, 0);
    ASSERT_GE(camera, 0);
    guard.camera_address = inet_addr("127.0.0.1");
    guard.camera_port = port_of(camera);
    guard.max_packet_id = last_packet_id(8 * 6, 1500);  // 2: leader 0, one payload, trailer 2
  }
  void TearDown() override {
    for (int fd : {rx, camera})
      if (fd >= 0) ::close(fd);
  }
  void send(int from, const Bytes& p) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port_of(rx));
    to.sin_addr.s_addr = inet_addr("127.0.0.1");
    ASSERT_EQ(::sendto(from, p.data(), p.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to),
              static_cast<ssize_t>(p.size()));
  }
  // What arrives until `accepted` datagrams came and `dropped` were counted (at most 5 s), then anything
  // more that is already there.
  std::vector<Bytes> receive(size_t accepted, int64_t dropped) const {
    std::vector<Bytes> got;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    auto take = [&](int timeout_ms) {
      pollfd p{rx, POLLIN, 0};
      if (::poll(&p, 1, timeout_ms) <= 0) return false;
      Bytes b(70000);
      const ssize_t n = ::recv(rx, b.data(), b.size(), MSG_DONTWAIT);
      if (n < 0) return false;
      b.resize(static_cast<size_t>(n));
      got.push_back(b);
      return true;
    };
    while ((got.size() < accepted || socket_drops(rx) < dropped) && std::chrono::steady_clock::now() < end)
      take(50);
    while (take(0)) {
    }
    return got;
  }
  int rx = -1, camera = -1;
  StreamGuard guard;
};

TEST(StreamGuard, TheLastPacketIdOfAFrame) {
  // 320x240 Mono8 in 1500-byte packets (1464 bytes of data each): 53 payloads between leader and trailer.
  EXPECT_EQ(last_packet_id(320 * 240, 1500), 54u);
  EXPECT_EQ(last_packet_id(1464, 1500), 2u);
  EXPECT_EQ(last_packet_id(1465, 1500), 3u);
  // A packet size the camera cannot have: one byte per packet, still bounded by GVSP's 24-bit ids.
  EXPECT_EQ(last_packet_id(100, 20), 101u);
  EXPECT_EQ(last_packet_id(size_t{1} << 30, 0), 0x00ffffffu);
}

TEST_F(Guarded, TheCamerasPacketsArriveAndNothingElse) {
  attach_stream_guard(rx, guard);
  const Bytes leader = gvsp(1, 1, 0, leader_body(1)), payload = gvsp(1, 3, 1, Bytes(48, 7)),
              trailer = gvsp(1, 2, 2, Bytes(8, 0));
  const int other_port = udp_socket("127.0.0.1", 0);
  ASSERT_GE(other_port, 0);
  send(other_port, payload);  // the camera's address, another port
  const int other_address = udp_socket("127.0.0.2", 0);
  int64_t dropped = 1;
  if (other_address >= 0) {
    send(other_address, payload);  // another address (loopback's 127/8 is local)
    ++dropped;
  }
  // Malformed, from the camera itself.
  Bytes finding1 = gvsp(1, 0x82, 0x7fffff, Bytes(92, 0xff));  // extended-ID bit: issue 14's 100 bytes
  const std::vector<Bytes> malformed = {
      finding1,
      Bytes{0, 0, 0, 1, 3, 0, 0},          // 7 bytes: no whole header
      gvsp(1, 4, 0, Bytes(16, 0)),         // all-in
      gvsp(1, 6, 1, Bytes(16, 0)),         // multizone
      gvsp(1, 7, 1, Bytes(16, 0)),         // multipart payload
      gvsp(1, 1, 0, leader_body(0x000a)),  // a multipart leader (its part sizes would size the table)
      gvsp(1, 1, 0, {0, 0, 0}),            // a leader too short to say its payload type
      gvsp(1, 3, 3, Bytes(48, 7)),         // a packet id past the trailer's
      gvsp(1, 2, 0xffffff, Bytes(8, 0)),   // a trailer claiming 16 M packets
  };
  for (const Bytes& p : malformed) send(camera, p);
  dropped += static_cast<int64_t>(malformed.size());
  for (const Bytes& p : {leader, payload, trailer}) send(camera, p);
  const auto got = receive(3, dropped);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], leader);
  EXPECT_EQ(got[1], payload);
  EXPECT_EQ(got[2], trailer);
  EXPECT_EQ(socket_drops(rx), dropped);
  for (int fd : {other_port, other_address})
    if (fd >= 0) ::close(fd);
}

TEST_F(Guarded, WithoutTheCamerasSourcePortAnyPortOfItsAddressIsTaken) {
  guard.camera_port = 0;  // a camera without GevSCSP (Aravis's fake camera)
  attach_stream_guard(rx, guard);
  const int other_port = udp_socket("127.0.0.1", 0);
  ASSERT_GE(other_port, 0);
  const Bytes payload = gvsp(2, 3, 1, Bytes(48, 9));
  send(other_port, payload);
  send(camera, payload);
  send(camera, gvsp(2, 0x83, 1, Bytes(48, 9)));  // still no extended ids
  const auto got = receive(2, 1);
  EXPECT_EQ(got.size(), 2u);
  EXPECT_EQ(socket_drops(rx), 1);
  ::close(other_port);
}

TEST_F(Guarded, TheGuardCannotBeReplacedOrRemoved) {
  attach_stream_guard(rx, guard);
  EXPECT_NE(setsockopt(rx, SOL_SOCKET, SO_DETACH_FILTER, nullptr, 0), 0);
  std::vector<sock_filter> accept_all = {{BPF_RET | BPF_K, 0, 0, 0xffffffff}};
  sock_fprog prog{1, accept_all.data()};
  EXPECT_NE(setsockopt(rx, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog), 0);
}

// The control socket's guard: acknowledgements only from the camera's GVCP port (a PENDING_ACK from
// anyone else would make Aravis wait up to 65 s more).
TEST_F(Guarded, AControlSocketTakesOnlyTheCamerasGvcpPort) {
  const int gvcp = udp_socket("127.0.0.5", 3956);
  if (gvcp < 0) GTEST_SKIP() << "127.0.0.5:3956 is taken";  // (bound by another process)
  attach_control_guard(rx, inet_addr("127.0.0.5"));
  const int same_address = udp_socket("127.0.0.5", 0);
  const int same_port = udp_socket("127.0.0.6", 3956);
  ASSERT_GE(same_address, 0);
  // A pending ack (GVCP header: status, command 0x0089, length, id, then its timeout).
  const Bytes pending = {0, 0, 0x00, 0x89, 0, 4, 0, 1, 0, 0, 0xff, 0xff};
  send(same_address, pending);
  int64_t dropped = 1;
  if (same_port >= 0) {
    send(same_port, pending);
    ++dropped;
  }
  const Bytes ack = {0, 0, 0x00, 0x81, 0, 4, 0, 1, 0, 0, 0, 7};
  send(gvcp, ack);
  const auto got = receive(1, dropped);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], ack);
  EXPECT_EQ(socket_drops(rx), dropped);
  for (int fd : {gvcp, same_address, same_port})
    if (fd >= 0) ::close(fd);
}

TEST_F(Guarded, TheSocketIsFoundByItsLocalAddressAndPort) {
  EXPECT_EQ(find_udp_socket(inet_addr("127.0.0.1"), port_of(rx)), rx);
  EXPECT_EQ(find_udp_socket(inet_addr("127.0.0.1"), port_of(camera)), camera);
  EXPECT_EQ(find_udp_socket(inet_addr("127.0.0.3"), port_of(rx)), -1);
}

}  // namespace
}  // namespace headtrack::capture
