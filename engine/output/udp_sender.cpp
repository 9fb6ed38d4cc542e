#include "engine/output/udp_sender.hpp"

#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

namespace headtrack::engine::output {
namespace {

[[noreturn]] void bad(std::string_view spec, const std::string& why) {
  throw EndpointError("bad UDP destination '" + std::string(spec) + "': " + why);
}

}  // namespace

std::string Endpoint::to_string() const {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

Endpoint parse_endpoint(std::string_view spec) {
  if (spec.empty()) {
    bad(spec, "empty; expected HOST:PORT, e.g. 127.0.0.1:4242");
  }
  std::string_view host;
  std::string_view port;
  if (spec.front() == '[') {
    const auto close = spec.find(']');
    if (close == std::string_view::npos) {
      bad(spec, "'[' without ']'; expected [IPV6]:PORT");
    }
    host = spec.substr(1, close - 1);
    if (close + 1 >= spec.size() || spec[close + 1] != ':') {
      bad(spec, "expected ':PORT' after ']'");
    }
    port = spec.substr(close + 2);
  } else {
    const auto colon = spec.rfind(':');
    if (colon == std::string_view::npos) {
      bad(spec, "no port; expected HOST:PORT, e.g. 127.0.0.1:4242");
    }
    host = spec.substr(0, colon);
    port = spec.substr(colon + 1);
    if (host.find(':') != std::string_view::npos) {
      bad(spec, "an IPv6 address must be written [ADDRESS]:PORT");
    }
  }
  if (host.empty()) {
    bad(spec, "no host before ':PORT'");
  }
  if (port.empty()) {
    bad(spec, "no port after the ':'");
  }
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (ec != std::errc() || end != port.data() + port.size()) {
    bad(spec, "port '" + std::string(port) + "' is not a number");
  }
  if (value < 1 || value > 65535) {
    bad(spec, "port " + std::string(port) + " is not in 1..65535");
  }
  return Endpoint{std::string(host), static_cast<uint16_t>(value)};
}

UdpSender::UdpSender(Endpoint destination) : destination_(std::move(destination)) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_flags = AI_NUMERICSERV;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(destination_.port);
  const int rc = ::getaddrinfo(destination_.host.c_str(), port.c_str(), &hints, &found);
  if (rc != 0 || found == nullptr) {
    throw EndpointError("bad UDP destination '" + destination_.to_string() + "': cannot resolve host '" +
                        destination_.host + "': " + ::gai_strerror(rc));
  }
  // Prefer IPv4: "localhost" often lists ::1 first, and a receiver bound to an IPv4 address (as opentrack
  // usually is) would never see packets sent there.
  const addrinfo* chosen = found;
  for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
    if (a->ai_family == AF_INET) {
      chosen = a;
      break;
    }
  }
  static_assert(sizeof(address_) >= sizeof(sockaddr_storage));
  std::memcpy(address_, chosen->ai_addr, chosen->ai_addrlen);
  address_len_ = static_cast<unsigned>(chosen->ai_addrlen);
  const int family = chosen->ai_family;
  ::freeaddrinfo(found);
  fd_ = ::socket(family, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    throw std::runtime_error("UDP destination " + destination_.to_string() +
                             ": cannot open a socket: " + std::strerror(errno));
  }
  // Connected: the kernel checks the route and the permission now, and only the destination's answers
  // (ICMP errors) reach this socket.
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(address_), static_cast<socklen_t>(address_len_)) !=
      0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    const std::string why =
        err == EACCES ? "it is a broadcast address (sending there needs a permission headtrack does "
                        "not ask for; give the receiver's own address)"
                      : std::string(std::strerror(err));
    throw EndpointError("bad UDP destination '" + destination_.to_string() + "': cannot send there: " + why);
  }
}

UdpSender::~UdpSender() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

bool UdpSender::send(std::span<const uint8_t> bytes) noexcept {
  const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n == static_cast<ssize_t>(bytes.size())) {
    ++sent_;
    return true;
  }
  const int err = n < 0 ? errno : EMSGSIZE;
  last_errno_ = err;
  if (err == ECONNREFUSED) {
    ++refused_;
  } else {
    ++failed_;
  }
  if (!warned_ && warn_) {
    warned_ = true;
    try {
      warn_(err == ECONNREFUSED
                ? "UDP " + destination_.to_string() +
                      ": nobody is listening (connection refused); still sending, the refusals "
                      "are counted in the end report"
                : "UDP " + destination_.to_string() + ": a packet could not be sent (" + std::strerror(err) +
                      "); the failures are counted in the end report");
    } catch (...) {
      // A warning that cannot be printed is not worth stopping the output for.
    }
  }
  return false;
}

std::string UdpSender::summary() const {
  std::string s = std::to_string(sent_) + " sent, " + std::to_string(refused_) +
                  " refused (nobody listening), " + std::to_string(failed_) + " failed";
  if (failed_ > 0 && last_errno_ != 0 && last_errno_ != ECONNREFUSED)
    s += std::string(" (") + std::strerror(last_errno_) + ")";
  return s;
}

void PoseOutput::set_warning(const std::function<void(const std::string&)>& warn) {
  opentrack_.set_warning(warn);
  if (headtrack_) headtrack_->set_warning(warn);
}

PoseOutput::PoseOutput(const UdpOutputConfig& config) : opentrack_(config.opentrack) {
  if (config.headtrack) {
    headtrack_.emplace(*config.headtrack);
  }
}

int64_t PoseOutput::send(HeadtrackPacket packet, const std::optional<packet::Vec3>& opentrack_mm) noexcept {
  packet.send_ns = steady_now_ns();
  if (headtrack_) {
    const auto bytes = encode_headtrack(packet);
    headtrack_->send(bytes);
  }
  if (packet.valid) {
    const auto bytes =
        encode_opentrack(opentrack_mm ? packet::opentrack_pose(*opentrack_mm) : to_opentrack(packet));
    opentrack_.send(bytes);
  }
  return packet.send_ns;
}

int64_t PoseOutput::send_headtrack(HeadtrackPacket packet) noexcept {
  packet.send_ns = steady_now_ns();
  if (headtrack_) headtrack_->send(encode_headtrack(packet));
  return packet.send_ns;
}

UdpOutputConfig udp_config(std::string_view opentrack, std::string_view headtrack) {
  UdpOutputConfig c;
  c.opentrack = parse_endpoint(opentrack);
  if (!headtrack.empty()) {
    c.headtrack = parse_endpoint(headtrack);
  } else {
    if (c.opentrack.port == 65535)
      throw std::invalid_argument(std::string(opentrack) +
                                  ": port 65535 leaves no next port for the headtrack packet (give it one)");
    c.headtrack = Endpoint{c.opentrack.host, static_cast<uint16_t>(c.opentrack.port + 1)};
  }
  return c;
}

}  // namespace headtrack::engine::output
