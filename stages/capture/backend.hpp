// Camera backends, registered by input prefix (as libcamera's pipeline handlers register with
// REGISTER_PIPELINE_HANDLER): each backend folder (capture/NAME/) registers itself from its own file,
//
//   const capture::BackendRegistration kRegistration{{"aravis", "GigE Vision and USB3 Vision ...", true,
//                                                     &open_aravis_source}};
//
// and the build links every backend it was configured with (stages/capture/CMakeLists.txt). Nothing
// here or above names a backend: the inputs `NAME:LEFT,RIGHT` (two cameras) and, for a backend that
// takes them, `NAME-sbs:CAM` (one camera, left | right side by side) go to the backend registered as
// NAME.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "capture/capture_types.hpp"
#include "capture/live_source.hpp"

namespace headtrack::capture {

struct CameraBackend {
  std::string name;           // the input prefix without ':' ("aravis")
  std::string description;    // one line for --help
  bool side_by_side = false;  // also takes NAME-sbs:CAM
  // Opens the cameras; throws io::InputError naming the input or the camera on any failure.
  std::function<std::unique_ptr<LiveSource>(const CameraSpec&, const CaptureOptions&)> open;
};

// One static object in the backend's own file registers it before main().
class BackendRegistration {
 public:
  explicit BackendRegistration(CameraBackend backend);
};

// The backends this build has, by name.
std::vector<const CameraBackend*> camera_backends();
const CameraBackend* find_backend(const std::string& name);

// True if `spec` is NAME:... or NAME-sbs:... of a backend this build has.
bool is_camera_spec(const std::string& spec);
// NAME:LEFT,RIGHT or NAME-sbs:CAM, whatever NAME. Throws io::InputError naming the spec on a missing
// prefix, a missing, empty or doubled camera name.
CameraSpec parse_camera_spec(const std::string& spec);

// Opens a camera input through its backend. Throws io::InputError naming the spec when no backend of
// this build takes it (the message lists those it has), or the backend's own error.
std::unique_ptr<LiveSource> open_cameras(const std::string& spec, const CaptureOptions& options = {});

}  // namespace headtrack::capture
