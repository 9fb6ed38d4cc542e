// The one entry point for live camera inputs, whether or not this build has Aravis, so callers
// (io::open_source, the CLI) need no #if:
//   if (capture::is_camera_spec(spec)) return capture::open_camera_source(spec, options);
#pragma once

#include <memory>
#include <string>

#include "capture/capture_types.hpp"
#include "io/frame_source.hpp"

namespace headtrack::capture {

// True if this build can open cameras (HEADTRACK_WITH_ARAVIS).
bool cameras_available();

// Opens "aravis:LEFT,RIGHT" or "aravis-sbs:CAM" (capture/aravis/aravis_source.hpp). Throws
// io::InputError naming the spec or the camera on any failure, including a build without Aravis.
std::unique_ptr<io::FrameSource> open_camera_source(const std::string& spec,
                                                    const CaptureOptions& options = {});

}  // namespace headtrack::capture
