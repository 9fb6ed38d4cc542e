// Receives headtrack packets and prints one line per packet: the example of README.md ("UDP output"),
// built by tests/install against an installed headtrack, with CMake and with pkg-config.
//   receive [PORT [COUNT]]   PORT default 4243 (0: any free port), stop after COUNT packets (default: never)
#include <headtrack/receiver.hpp>

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  const auto port = static_cast<uint16_t>(argc > 1 ? std::atoi(argv[1]) : 4243);
  const long count = argc > 2 ? std::atol(argv[2]) : -1;
  headtrack::packet::Receiver rx(port);
  std::printf("listening on port %u\n", static_cast<unsigned>(rx.port()));
  std::fflush(stdout);
  for (long n = 0; count < 0 || n < count; ++n) {
    const auto p = rx.receive(10000);  // 10 s without a packet: give up
    if (!p) {
      std::printf("no packet for 10 s\n");
      return 1;
    }
    // The camera's frame: x right, y down, z away from the camera, mm.
    const char* mode = p->mode == headtrack::packet::Mode::track ? "track" : "recognize";
    if (p->valid)
      std::printf("frame %lld %s x %.3f y %.3f z %.3f mm, %.1f us after sending\n",
                  static_cast<long long>(p->frame_id), mode, p->smoothed_mm.x, p->smoothed_mm.y,
                  p->smoothed_mm.z,
                  static_cast<double>(headtrack::packet::monotonic_ns() - p->send_ns) / 1e3);
    else
      std::printf("frame %lld %s no position\n", static_cast<long long>(p->frame_id), mode);
  }
  return 0;
}
