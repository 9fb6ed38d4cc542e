// UDP output: the opentrack packet to HOST:PORT (default 127.0.0.1:4242) and the headtrack packet on its
// own port (default 127.0.0.1:4243). Packet layouts: packets.hpp.
//
// Sending never blocks and never allocates: a non-blocking datagram socket, resolved and connected to its
// destination once at construction, so a destination the packets cannot reach (a broadcast address,
// which needs a permission headtrack does not ask for; no route) is refused before the run, and nothing
// but the destination can answer the socket. Nobody listening (ICMP port unreachable, seen by the next
// send as ECONNREFUSED) is counted as refused, not an error: UDP output is fire-and-forget, as opentrack
// expects, and a receiver that starts later gets the packets from then on. A packet the kernel refuses
// (buffer full, any other error) is counted as failed, not retried. The first refusal or failure of a
// sender is reported once through its warning hook.
#pragma once

#include <cstdint>
#include <functional>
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
  // Resolves the host (numeric addresses without any lookup), opens the socket and connects it. Throws
  // EndpointError for a host that does not resolve or a destination the socket cannot send to,
  // std::runtime_error if no socket can be opened.
  explicit UdpSender(Endpoint destination);
  ~UdpSender();
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

  // One datagram. False if it was not sent (counted in refused() or failed()).
  bool send(std::span<const uint8_t> bytes) noexcept;

  // Called once, on the first datagram not sent, with a line saying why (from the sending thread).
  void set_warning(std::function<void(const std::string&)> warn) { warn_ = std::move(warn); }

  const Endpoint& destination() const noexcept { return destination_; }
  uint64_t sent() const noexcept { return sent_; }
  uint64_t refused() const noexcept { return refused_; }  // nobody listening at the destination
  uint64_t failed() const noexcept { return failed_; }    // any other error (buffer full, ...)
  int last_error() const noexcept { return last_errno_; }
  // "300 sent, 2 refused (nobody listening), 0 failed"
  std::string summary() const;

 private:
  Endpoint destination_;
  int fd_ = -1;
  alignas(8) unsigned char address_[128] = {};  // sockaddr_storage, kept opaque here
  unsigned address_len_ = 0;
  uint64_t sent_ = 0;
  uint64_t refused_ = 0;
  uint64_t failed_ = 0;
  int last_errno_ = 0;
  bool warned_ = false;
  std::function<void(const std::string&)> warn_;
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
  // position is valid (opentrack keeps the last pose while the head is lost): the packet's smoothed
  // position, or `opentrack_mm` when given (the position predicted ahead, track --predict-ms).
  // Returns send_ns.
  int64_t send(HeadtrackPacket packet,
               const std::optional<packet::Vec3>& opentrack_mm = std::nullopt) noexcept;

  // The headtrack packet alone (stamped as send() does): another tracked user's in the same frame
  // (track --max-users). Returns send_ns.
  int64_t send_headtrack(HeadtrackPacket packet) noexcept;

  // Both senders' warning hook (UdpSender::set_warning).
  void set_warning(const std::function<void(const std::string&)>& warn);

  const UdpSender& opentrack() const noexcept { return opentrack_; }
  const UdpSender* headtrack() const noexcept { return headtrack_ ? &*headtrack_ : nullptr; }

 private:
  UdpSender opentrack_;
  std::optional<UdpSender> headtrack_;
};

}  // namespace headtrack::engine::output
