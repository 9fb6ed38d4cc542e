// Camera -> subscriber latency of the DDS output beside the UDP output's, in one run (issue 20, item 3).
// Receives what one `headtrack track --dds TOPIC --udp 127.0.0.1:PORT --camera-clock realtime` sends
// from live cameras whose timestamps are this host's CLOCK_REALTIME (Aravis's fake cameras): the
// headtrack packet on UDP port PORT + 1 (a blocking socket on its own thread) and the TrackState on
// rt/TOPIC/state (best effort, keep last: track's default QoS; a wait set on its own thread), and for
// each frame it stamps CLOCK_REALTIME at reception minus the camera's timestamp. Prints p50, p90, p99,
// max per path over the frames both received (after --warmup frames), as a Markdown table.
//
//   dds_udp_latency --topic T --port P --seconds S [--warmup N]
#include <arpa/inet.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "engine/output/dds_output.hpp"
#include "engine/output/packets.hpp"

namespace {

int64_t realtime_ns() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

double pct(std::vector<int64_t> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<size_t>(
      std::min<double>(static_cast<double>(v.size()) - 1, p / 100.0 * static_cast<double>(v.size())));
  return static_cast<double>(v[i]) / 1e6;
}

}  // namespace

int main(int argc, char** argv) {
  std::string topic = "headtrack/pose";
  int port = 5555;
  double seconds = 10;
  int64_t warmup = 50;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--topic")
      topic = v;
    else if (k == "--port")
      port = std::atoi(v.c_str());
    else if (k == "--seconds")
      seconds = std::atof(v.c_str());
    else if (k == "--warmup")
      warmup = std::atoll(v.c_str());
    else {
      fmt::print(stderr, "dds_udp_latency: unknown option {}\n", k);
      return 2;
    }
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port + 1));
  timeval tv{0, 100'000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    fmt::print(stderr, "dds_udp_latency: cannot bind UDP port {}\n", port + 1);
    return 1;
  }
  headtrack::engine::output::DdsStateReader reader({topic},
                                                   headtrack::engine::output::DdsReliability::best_effort);
  std::mutex m;
  std::map<int64_t, int64_t> udp, dds;  // frame id -> receive - camera (ns)
  std::atomic<bool> stop{false};
  std::thread udp_thread([&] {
    uint8_t buf[512];
    while (!stop) {
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      const int64_t now = realtime_ns();
      if (n <= 0) continue;
      try {
        const auto p = headtrack::engine::output::decode_headtrack({buf, static_cast<size_t>(n)});
        std::lock_guard lock(m);
        udp[p.frame_id] = now - p.camera_ns;
      } catch (const headtrack::engine::output::PacketError&) {
      }
    }
  });
  std::thread dds_thread([&] {
    while (!stop)
      reader.wait(100'000'000, [&](size_t, const headtrack::engine::output::TrackState& s) {
        const int64_t now = realtime_ns();
        std::lock_guard lock(m);
        dds[s.frame_id_number] = now - s.camera_ns;
      });
  });
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  stop = true;
  udp_thread.join();
  dds_thread.join();
  std::vector<int64_t> u, d, diff;
  int64_t first = -1;
  for (const auto& [f, l] : udp) {
    const auto it = dds.find(f);
    if (it == dds.end()) continue;
    if (first < 0) first = f;
    if (f - first < warmup) continue;
    u.push_back(l);
    d.push_back(it->second);
    diff.push_back(it->second - l);
  }
  fmt::print("received: UDP {} frames, DDS {} frames, both {} (after {} warm-up frames)\n", udp.size(),
             dds.size(), u.size(), warmup);
  fmt::print("| path (camera -> subscriber) | p50 ms | p90 ms | p99 ms | max ms |\n|---|---|---|---|---|\n");
  fmt::print("| UDP headtrack packet | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", pct(u, 50), pct(u, 90),
             pct(u, 99), pct(u, 100));
  fmt::print("| DDS TrackState (best effort) | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", pct(d, 50), pct(d, 90),
             pct(d, 99), pct(d, 100));
  fmt::print("| DDS - UDP, same frame | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", pct(diff, 50), pct(diff, 90),
             pct(diff, 99), pct(diff, 100));
  ::close(fd);
  return u.empty() ? 1 : 0;
}
