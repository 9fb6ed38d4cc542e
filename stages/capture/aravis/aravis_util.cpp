#include "capture/aravis/aravis_util.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>

namespace headtrack::capture {

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int64_t arrival_on_steady(int64_t realtime_ns) {
  const int64_t steady = steady_ns();
  const int64_t real = std::chrono::duration_cast<std::chrono::nanoseconds>(
                           std::chrono::system_clock::now().time_since_epoch())
                           .count();
  return std::min(steady, realtime_ns + (steady - real));
}

// Throws CameraError("WHAT: aravis message") if `error` is set, and frees it.
void check(GError*& error, const std::string& what) {
  if (error == nullptr) return;
  std::string message = what + ": " + error->message;
  g_clear_error(&error);
  throw CameraError(message);
}

const char* status_name(ArvBufferStatus s) {
  switch (s) {
    case ARV_BUFFER_STATUS_SUCCESS:
      return "success";
    case ARV_BUFFER_STATUS_CLEARED:
      return "cleared";
    case ARV_BUFFER_STATUS_TIMEOUT:
      return "timeout";
    case ARV_BUFFER_STATUS_MISSING_PACKETS:
      return "missing_packets";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID:
      return "wrong_packet_id";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH:
      return "size_mismatch";
    case ARV_BUFFER_STATUS_FILLING:
      return "filling";
    case ARV_BUFFER_STATUS_ABORTED:
      return "aborted";
    default:
      return "unknown";
  }
}

std::string fmt_num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string fmt_rate(const char* verb, double fps) {
  return std::string(verb) + " " + fmt_num(fps) + " fps";
}

}  // namespace headtrack::capture
