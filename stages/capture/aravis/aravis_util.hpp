// What the Aravis backend's files share: its errors, the steady clock, Aravis's GError turned into
// exceptions, and how numbers are written in its messages. Internal to capture/aravis/.
#pragma once

#include <arv.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace headtrack::capture {

int64_t steady_ns();

// A buffer's system timestamp (Aravis: CLOCK_REALTIME when its first packet arrived) on the steady clock,
// with the two clocks' offset read now; never later than now.
int64_t arrival_on_steady(int64_t realtime_ns);

// A failure to open, configure or stream one camera; the caller puts the camera's name in front.
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
// The camera cannot run at CaptureOptions::roi_fps, even at its smallest region.
class RegionRateRefused : public CameraError {
 public:
  using CameraError::CameraError;
};

// A camera that does not take a region move while it streams (a feature locked during acquisition,
// read-only, or a write refused): the move is made with acquisition stopped instead.
class MoveRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws CameraError("WHAT: aravis message") if `error` is set, and frees it.
void check(GError*& error, const std::string& what);

// A buffer status as the end report names it ("missing_packets", ...).
const char* status_name(ArvBufferStatus s);

std::string fmt_num(double v);                       // "%g"
std::string fmt_rate(const char* verb, double fps);  // "refuses 200 fps"

}  // namespace headtrack::capture
