#include "capture/aravis/stream_guard.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <linux/filter.h>
#include <linux/sock_diag.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "capture/aravis/aravis_util.hpp"

namespace headtrack::capture {

namespace {

// Offsets in what a UDP socket's filter sees: the UDP header, then the GVSP packet.
constexpr uint32_t kUdp = 8;
constexpr uint32_t kGvspInfo = kUdp + 4;            // extended-ID bit and content type, then 24-bit packet id
constexpr uint32_t kLeaderPayloadType = kUdp + 10;  // a leader's payload type (after its 2-byte flags)
constexpr uint32_t kProtocolOverhead =
    20 + 8 + 8;  // IP, UDP and GVSP headers (Aravis's, without extended ids)

// A tiny assembler: jumps name labels, resolved to cBPF's forward offsets.
struct Program {
  struct Insn {
    uint16_t code;
    uint32_t k;
    int jt = -1, jf = -1;  // label ids, -1: next instruction
  };
  std::vector<Insn> insns;
  std::vector<int> labels;  // label id -> instruction index

  int label() {
    labels.push_back(-1);
    return static_cast<int>(labels.size()) - 1;
  }
  void place(int l) { labels[static_cast<size_t>(l)] = static_cast<int>(insns.size()); }
  void op(uint16_t code, uint32_t k) { insns.push_back({code, k}); }
  void jump(uint16_t code, uint32_t k, int jt, int jf) { insns.push_back({code, k, jt, jf}); }

  std::vector<sock_filter> assemble() const {
    std::vector<sock_filter> out;
    for (size_t i = 0; i < insns.size(); ++i) {
      const Insn& n = insns[i];
      auto offset = [&](int l) -> uint8_t {
        if (l < 0) return 0;
        const int to = labels[static_cast<size_t>(l)];
        const int d = to - static_cast<int>(i) - 1;
        if (to < 0 || d < 0 || d > 255) std::abort();  // a bug in the program below, not an input
        return static_cast<uint8_t>(d);
      };
      out.push_back(sock_filter{n.code, offset(n.jt), offset(n.jf), n.k});
    }
    return out;
  }
};

}  // namespace

uint32_t last_packet_id(size_t payload_bytes, uint32_t packet_size) {
  const size_t block = packet_size > kProtocolOverhead ? packet_size - kProtocolOverhead : 1;
  const size_t n = (payload_bytes + block - 1) / block + 1;
  return static_cast<uint32_t>(std::min<size_t>(n, 0x00ffffff));
}

std::vector<sock_filter> stream_guard_program(const StreamGuard& g) {
  Program p;
  const int drop = p.label(), leader = p.label(), check_id = p.label(), accept = p.label();
  const int format = p.label();
  // The source: the camera's address (and port).
  p.op(BPF_LD | BPF_W | BPF_ABS, static_cast<uint32_t>(SKF_NET_OFF + 12));
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, ntohl(g.camera_address), -1, drop);
  if (g.camera_port != 0) {
    p.op(BPF_LD | BPF_H | BPF_ABS, 0);
    p.jump(BPF_JMP | BPF_JEQ | BPF_K, g.camera_port, -1, drop);
  }
  // A whole GVSP header, without extended ids.
  p.op(BPF_LD | BPF_W | BPF_LEN, 0);
  p.jump(BPF_JMP | BPF_JGE | BPF_K, kUdp + 8, -1, drop);
  p.op(BPF_LD | BPF_B | BPF_ABS, kGvspInfo);
  p.jump(BPF_JMP | BPF_JSET | BPF_K, 0x80, drop, format);
  // Leader (1), trailer (2) or payload (3).
  p.place(format);
  p.op(BPF_ALU | BPF_AND | BPF_K, 0x7f);
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, 1, leader, -1);
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, 2, check_id, -1);
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, 3, check_id, drop);
  // A leader of an image.
  p.place(leader);
  p.op(BPF_LD | BPF_W | BPF_LEN, 0);
  p.jump(BPF_JMP | BPF_JGE | BPF_K, kLeaderPayloadType + 2, -1, drop);
  p.op(BPF_LD | BPF_H | BPF_ABS, kLeaderPayloadType);
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, 1, check_id, drop);
  // A packet id a frame of the buffer's size can have.
  p.place(check_id);
  p.op(BPF_LD | BPF_W | BPF_ABS, kGvspInfo);
  p.op(BPF_ALU | BPF_AND | BPF_K, 0x00ffffff);
  p.jump(BPF_JMP | BPF_JGT | BPF_K, g.max_packet_id, drop, accept);
  p.place(accept);
  p.op(BPF_RET | BPF_K, 0xffffffff);
  p.place(drop);
  p.op(BPF_RET | BPF_K, 0);
  return p.assemble();
}

std::vector<sock_filter> control_guard_program(in_addr_t camera_address) {
  Program p;
  const int drop = p.label();
  p.op(BPF_LD | BPF_W | BPF_ABS, static_cast<uint32_t>(SKF_NET_OFF + 12));
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, ntohl(camera_address), -1, drop);
  p.op(BPF_LD | BPF_H | BPF_ABS, 0);
  p.jump(BPF_JMP | BPF_JEQ | BPF_K, 3956, -1, drop);  // GVCP's port
  p.op(BPF_RET | BPF_K, 0xffffffff);
  p.place(drop);
  p.op(BPF_RET | BPF_K, 0);
  return p.assemble();
}

namespace {

void attach(int fd, std::vector<sock_filter> program, const char* what) {
  sock_fprog prog{static_cast<unsigned short>(program.size()), program.data()};
  if (setsockopt(fd, SOL_SOCKET, SO_ATTACH_FILTER, &prog, sizeof prog) != 0)
    throw CameraError(std::string("cannot filter its ") + what + " socket: " + std::strerror(errno));
  const int one = 1;
  if (setsockopt(fd, SOL_SOCKET, SO_LOCK_FILTER, &one, sizeof one) != 0)
    throw CameraError(std::string("cannot lock its ") + what + " socket's filter: " + std::strerror(errno));
}

}  // namespace

void attach_control_guard(int fd, in_addr_t camera_address) {
  attach(fd, control_guard_program(camera_address), "control");
}

std::vector<UdpSocket> unconnected_udp_sockets() {
  std::vector<UdpSocket> out;
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return out;
  while (const dirent* e = readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0' || fd == dirfd(dir)) continue;
    sockaddr_in a{};
    socklen_t len = sizeof a;
    if (getsockname(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&a), &len) != 0 ||
        a.sin_family != AF_INET)
      continue;
    int type = 0;
    socklen_t tlen = sizeof type;
    if (getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_TYPE, &type, &tlen) != 0 || type != SOCK_DGRAM)
      continue;
    sockaddr_in peer{};
    socklen_t plen = sizeof peer;
    if (getpeername(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&peer), &plen) == 0)
      continue;  // connected
    struct stat st {};
    if (fstat(static_cast<int>(fd), &st) != 0) continue;
    out.push_back(
        {static_cast<int>(fd), a.sin_addr.s_addr, ntohs(a.sin_port), static_cast<unsigned long>(st.st_ino)});
  }
  closedir(dir);
  return out;
}

std::mutex& control_socket_lock() {
  static std::mutex m;
  return m;
}

void attach_stream_guard(int fd, const StreamGuard& guard) {
  attach(fd, stream_guard_program(guard), "stream");
}

int find_udp_socket(in_addr_t local_address, uint16_t port) {
  for (const UdpSocket& u : unconnected_udp_sockets())
    if (u.address == local_address && u.port == port) return u.fd;
  return -1;
}

int64_t socket_drops(int fd) {
  if (fd < 0) return 0;
  std::array<uint32_t, SK_MEMINFO_VARS> info{};
  socklen_t len = sizeof info;
  if (getsockopt(fd, SOL_SOCKET, SO_MEMINFO, info.data(), &len) != 0 ||
      len <= SK_MEMINFO_DROPS * sizeof(uint32_t))
    return 0;
  return info[SK_MEMINFO_DROPS];
}

}  // namespace headtrack::capture
