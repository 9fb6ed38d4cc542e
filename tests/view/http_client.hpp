// A plain TCP client for the view's tests: one socket on 127.0.0.1, a request written by hand, the answer
// read as bytes (so a test can stop reading, or close, in the middle of a stream).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace headtrack::test {

class HttpSocket {
 public:
  explicit HttpSocket(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{20, 0};  // a read that gets nothing for this long fails the test instead of hanging it
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<uint16_t>(port));
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~HttpSocket() { close(); }
  HttpSocket(const HttpSocket&) = delete;
  HttpSocket& operator=(const HttpSocket&) = delete;

  bool connected() const { return connected_; }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  // GET path (sent exactly as given: no normalization of "..").
  bool get(const std::string& path) {
    const std::string req = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
    return ::send(fd_, req.data(), req.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(req.size());
  }
  // Sends `request` as it is (any method).
  bool send_raw(const std::string& request) {
    return ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(request.size());
  }
  // Reads until `data` holds at least n bytes (false at the end of the stream or a timeout).
  bool read_at_least(size_t n) {
    char buf[65536];
    while (data.size() < n) {
      const ssize_t got = ::recv(fd_, buf, sizeof buf, 0);
      if (got <= 0) return false;
      data.append(buf, static_cast<size_t>(got));
    }
    return true;
  }
  // Reads until `needle` appears at or after `from`; its position.
  std::optional<size_t> read_until(const std::string& needle, size_t from = 0) {
    while (true) {
      if (auto p = data.find(needle, from); p != std::string::npos) return p;
      if (!read_at_least(data.size() + 1)) return std::nullopt;
    }
  }
  // Reads the whole answer (Connection: close).
  void read_all() {
    while (read_at_least(data.size() + 1)) {
    }
  }
  int status() const {
    if (data.rfind("HTTP/1.1 ", 0) != 0 || data.size() < 12) return -1;
    return std::stoi(data.substr(9, 3));
  }
  std::string body() const {
    const auto p = data.find("\r\n\r\n");
    return p == std::string::npos ? std::string() : data.substr(p + 4);
  }

  std::string data;

 private:
  int fd_ = -1;
  bool connected_ = false;
};

}  // namespace headtrack::test
