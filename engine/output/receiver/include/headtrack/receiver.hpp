// Receiving headtrack packets (packet.hpp) on a UDP port: the headtrack receiver library's socket. The
// headtrack program sends them to the --udp port + 1 (4243 by default).
//
//   #include <headtrack/receiver.hpp>
//   headtrack::packet::Receiver rx(4243);            // binds 0.0.0.0:4243
//   while (auto p = rx.receive(1000))                 // waits up to 1 s for the next packet
//     if (p->valid) use(p->smoothed_mm);             // camera frame, mm, y down
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "headtrack/packet.hpp"

namespace headtrack::packet {

class Receiver {
 public:
  // Binds a UDP socket to host:port (port 0: a free port, see port()); host a numeric IPv4 or IPv6
  // address or a name. Throws std::system_error on a failure to bind, std::invalid_argument on a host
  // that does not resolve.
  explicit Receiver(uint16_t port, const std::string& host = "0.0.0.0");
  ~Receiver();
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  // The next headtrack packet, waiting at most timeout_ms (< 0: no limit); nullopt when none came in
  // time. Datagrams that are not headtrack packets are skipped and counted in rejected().
  std::optional<Packet> receive(int timeout_ms = -1);

  uint16_t port() const noexcept { return port_; }
  int fd() const noexcept { return fd_; }  // for a poll()/select() loop of the caller's own
  uint64_t received() const noexcept { return received_; }
  uint64_t rejected() const noexcept { return rejected_; }

 private:
  int fd_ = -1;
  uint16_t port_ = 0;
  uint64_t received_ = 0;
  uint64_t rejected_ = 0;
};

// This host's CLOCK_MONOTONIC in ns, the clock of send_ns: on the sender's host, monotonic_ns() - send_ns
// is how long the packet took to arrive.
int64_t monotonic_ns() noexcept;

}  // namespace headtrack::packet
