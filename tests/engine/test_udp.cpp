#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "engine/output/udp_sender.hpp"

namespace headtrack::engine::output {
namespace {

// A real UDP socket bound to 127.0.0.1 on a free port (port 0: the kernel picks one).
class Receiver {
 public:
  explicit Receiver(uint16_t port = 0) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    EXPECT_GE(fd_, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(port);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
    socklen_t len = sizeof(a);
    EXPECT_EQ(::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len), 0);
    port_ = ntohs(a.sin_port);
  }
  ~Receiver() { ::close(fd_); }
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  uint16_t port() const { return port_; }

  // The next datagram, or empty if none came within 5 s (a generous bound so a loaded machine passes;
  // on loopback the datagram is there at once).
  std::vector<uint8_t> receive(int timeout_ms = 5000) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) {
      return {};
    }
    std::vector<uint8_t> buf(2048);
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
    if (n < 0) {
      return {};
    }
    buf.resize(static_cast<std::size_t>(n));
    return buf;
  }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
};

TEST(Endpoint, ParsesHostAndPort) {
  EXPECT_EQ(parse_endpoint("127.0.0.1:4242"), (Endpoint{"127.0.0.1", 4242}));
  EXPECT_EQ(parse_endpoint("localhost:1"), (Endpoint{"localhost", 1}));
  EXPECT_EQ(parse_endpoint("[::1]:65535"), (Endpoint{"::1", 65535}));
  EXPECT_EQ(parse_endpoint("[::1]:5000").to_string(), "[::1]:5000");
  EXPECT_EQ(Endpoint{}.to_string(), "127.0.0.1:4242");
}

void expect_bad(const std::string& spec, const std::string& what) {
  try {
    parse_endpoint(spec);
    ADD_FAILURE() << "'" << spec << "' was accepted";
  } catch (const EndpointError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'" + spec + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
}

TEST(Endpoint, BadSpellingsAreClearErrors) {
  expect_bad("", "empty");
  expect_bad("localhost", "no port");
  expect_bad(":4242", "no host");
  expect_bad("localhost:", "no port after");
  expect_bad("localhost:42x", "not a number");
  expect_bad("localhost:-1", "not a number");
  expect_bad("localhost:0", "not in 1..65535");
  expect_bad("localhost:70000", "not in 1..65535");
  expect_bad("::1:4242", "[ADDRESS]:PORT");
  expect_bad("[::1", "without ']'");
  expect_bad("[::1]4242", "':PORT'");
}

TEST(UdpSender, SendsADatagramToAListeningSocket) {
  Receiver rx;
  UdpSender tx(Endpoint{"127.0.0.1", rx.port()});
  const std::vector<uint8_t> bytes = {1, 2, 3, 4, 5};
  EXPECT_TRUE(tx.send(bytes));
  EXPECT_EQ(rx.receive(), bytes);
  EXPECT_EQ(tx.sent(), 1u);
  EXPECT_EQ(tx.failed(), 0u);
}

TEST(UdpSender, ResolvesLocalhostToIpv4) {
  Receiver rx;
  UdpSender tx(Endpoint{"localhost", rx.port()});
  const std::vector<uint8_t> bytes = {9};
  EXPECT_TRUE(tx.send(bytes));
  EXPECT_EQ(rx.receive(), bytes) << "localhost should reach a receiver bound to 127.0.0.1";
}

// Connected, the socket learns from the ICMP port-unreachable that nobody listens: the next send is
// refused (ECONNREFUSED), counted as such, warned once, and sending goes on; a receiver that starts
// later gets the packets (issue 14, finding 15: send errors were not reported).
TEST(UdpSender, NobodyListeningIsCountedWarnedOnceAndSendingGoesOn) {
  uint16_t port = 0;
  {
    Receiver gone;
    port = gone.port();
  }
  UdpSender tx(Endpoint{"127.0.0.1", port});
  std::vector<std::string> warnings;
  tx.set_warning([&](const std::string& w) { warnings.push_back(w); });
  const std::vector<uint8_t> bytes = {1};
  for (int i = 0; i < 20; ++i) tx.send(bytes);
  EXPECT_GT(tx.refused(), 0u);
  EXPECT_EQ(tx.failed(), 0u);
  EXPECT_EQ(tx.sent() + tx.refused(), 20u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("nobody is listening"), std::string::npos) << warnings[0];
  EXPECT_NE(tx.summary().find("refused (nobody listening)"), std::string::npos) << tx.summary();

  Receiver late(port);
  bool arrived = false;
  for (int i = 0; i < 5 && !arrived; ++i) {
    tx.send(bytes);
    arrived = late.receive(200) == bytes;
  }
  EXPECT_TRUE(arrived) << "a receiver that starts later gets the packets";
  EXPECT_EQ(warnings.size(), 1u) << "warned once";
}

// A destination the packets cannot reach is refused before the run, not failed silently on every send
// (finding 15: --udp 255.255.255.255:4242 sent nothing, EACCES on every packet).
TEST(UdpSender, ABroadcastDestinationIsRefusedAtStart) {
  try {
    UdpSender tx(Endpoint{"255.255.255.255", 4242});
    ADD_FAILURE() << "a broadcast destination was accepted";
  } catch (const EndpointError& e) {
    EXPECT_NE(std::string(e.what()).find("broadcast address"), std::string::npos) << e.what();
  }
}

TEST(UdpConfig, TheHeadtrackPortNeverWrapsToZero) {
  EXPECT_EQ(udp_config("127.0.0.1:65534").headtrack->port, 65535);
  EXPECT_THROW(udp_config("127.0.0.1:65535"), std::invalid_argument);
  EXPECT_EQ(udp_config("127.0.0.1:65535", "127.0.0.1:4000").headtrack->port, 4000);
}

TEST(PoseOutput, SendsBothPacketsToTheirPorts) {
  Receiver opentrack;
  Receiver headtrack;
  PoseOutput out(
      UdpOutputConfig{Endpoint{"127.0.0.1", opentrack.port()}, Endpoint{"127.0.0.1", headtrack.port()}});

  // A frame without a position: the headtrack packet only.
  HeadtrackPacket lost;
  lost.frame_id = 1;
  lost.mode = packet::Mode::recognize;
  lost.valid = false;
  const int64_t sent_lost = out.send(lost);

  HeadtrackPacket found;
  found.frame_id = 2;
  found.camera_ns = 777;
  found.mode = packet::Mode::track;
  found.side = Side::left;
  found.valid = true;
  found.confidence = 4.5f;
  found.raw_mm = {100, 50, 650};
  found.smoothed_mm = {102, 48, 640};
  const int64_t sent_found = out.send(found);

  const auto h1 = headtrack.receive();
  const auto h2 = headtrack.receive();
  ASSERT_EQ(h1.size(), kHeadtrackPacketSize);
  ASSERT_EQ(h2.size(), kHeadtrackPacketSize);
  const auto d1 = decode_headtrack(h1);
  const auto d2 = decode_headtrack(h2);
  EXPECT_EQ(d1.frame_id, 1);
  EXPECT_FALSE(d1.valid);
  EXPECT_EQ(d1.send_ns, sent_lost);
  found.send_ns = sent_found;
  EXPECT_EQ(d2, found);
  EXPECT_GE(sent_found, sent_lost);

  // The first opentrack packet is the found frame's: none was sent for the lost one.
  const auto o = opentrack.receive();
  ASSERT_EQ(o.size(), kOpentrackPacketSize);
  const auto pose = decode_opentrack(o);
  EXPECT_DOUBLE_EQ(pose.x_cm, 10.2);
  EXPECT_DOUBLE_EQ(pose.y_cm, -4.8);  // opentrack: y up
  EXPECT_DOUBLE_EQ(pose.z_cm, 64.0);
  EXPECT_EQ(pose.yaw_deg, 0);
  EXPECT_EQ(out.opentrack().sent(), 1u);
  ASSERT_NE(out.headtrack(), nullptr);
  EXPECT_EQ(out.headtrack()->sent(), 2u);
}

TEST(PoseOutput, HeadtrackPacketCanBeTurnedOff) {
  Receiver opentrack;
  PoseOutput out(UdpOutputConfig{Endpoint{"127.0.0.1", opentrack.port()}, std::nullopt});
  HeadtrackPacket p;
  p.valid = true;
  p.smoothed_mm = {10, 20, 30};
  out.send(p);
  EXPECT_EQ(out.headtrack(), nullptr);
  const auto pose = decode_opentrack(opentrack.receive());
  EXPECT_DOUBLE_EQ(pose.z_cm, 3.0);
}

}  // namespace
}  // namespace headtrack::engine::output
