// UDP output: the opentrack packet to HOST:PORT (default 127.0.0.1:4242) and the headtrack packet on its
// own port (default 127.0.0.1:4243). Packet layouts: packets.hpp.
//
// Sending never blocks and never allocates: a non-blocking datagram socket, resolved once at
// construction. The sockets are not connected, so nobody listening (ICMP port unreachable) is not an
// error: UDP output is fire-and-forget, as opentrack expects. A packet the kernel refuses (buffer full)
// is counted, not retried.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "engine/output/packets.hpp"

namespace headtrack::engine::output {

inline constexpr uint16_t kDefaultOpentrackPort = 4242;
inline constexpr uint16_t kDefaultHeadtrackPort = 4243;

// A bad HOST:PORT, or a host that does not resolve. The message quotes the text and says what is wrong.
class EndpointError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct Endpoint {
  std::string host = "127.0.0.1";
  uint16_t port = kDefaultOpentrackPort;
  std::string to_string() const;  // "host:port", "[v6]:port"
  bool operator==(const Endpoint&) const = default;
};

// "HOST:PORT" with HOST a name or an IPv4 address, or "[IPV6]:PORT"; PORT 1..65535.
Endpoint parse_endpoint(std::string_view spec);

class UdpSender {
 public:
  // Resolves the host (numeric addresses without any lookup) and opens the socket. Throws EndpointError
  // for a host that does not resolve, std::runtime_error if no socket can be opened.
  explicit UdpSender(Endpoint destination);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  // One datagram. False if the kernel refused it (counted in failed()).
  bool send(std::span<const uint8_t> bytes) noexcept;

  const Endpoint& destination() const noexcept { return destination_; }
  uint64_t sent() const noexcept { return sent_; }
  uint64_t failed() const noexcept { return failed_; }

 private:
  Endpoint destination_;
  int fd_ = -1;
  alignas(8) unsigned char address_[128] = {};  // sockaddr_storage, kept opaque here
  unsigned address_len_ = 0;
  uint64_t sent_ = 0;
  uint64_t failed_ = 0;
};

struct UdpOutputConfig {
  Endpoint opentrack{"127.0.0.1", kDefaultOpentrackPort};
  std::optional<Endpoint> headtrack = Endpoint{"127.0.0.1", kDefaultHeadtrackPort};  // nullopt: not sent
};

// The command line's UDP settings: the opentrack packet to `opentrack` (HOST:PORT), the headtrack
// packet to `headtrack` (HOST:PORT), or when that is empty to the same host at the next port. Throws
// std::invalid_argument naming the text (a bad endpoint; port 65535 leaves no next port).
UdpOutputConfig udp_config(std::string_view opentrack, std::string_view headtrack = {});

// Both packets for each frame. Not thread-safe: one output node calls it.
class PoseOutput {
 public:
  explicit PoseOutput(const UdpOutputConfig& config);

  // Stamps send_ns (steady clock) and sends the headtrack packet, then the opentrack packet if the
  // position is valid (opentrack keeps the last pose while the head is lost). Returns send_ns.
  int64_t send(HeadtrackPacket packet) noexcept;

  const UdpSender& opentrack() const noexcept { return opentrack_; }
  const UdpSender* headtrack() const noexcept { return headtrack_ ? &*headtrack_ : nullptr; }

 private:
  UdpSender opentrack_;
  std::optional<UdpSender> headtrack_;
};

}  // namespace headtrack::engine::output
