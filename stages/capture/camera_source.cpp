#include "capture/camera_source.hpp"

#if HEADTRACK_HAVE_ARAVIS
#include "capture/aravis/aravis_source.hpp"
#endif

namespace headtrack::capture {

bool cameras_available() {
#if HEADTRACK_HAVE_ARAVIS
  return true;
#else
  return false;
#endif
}

std::unique_ptr<io::FrameSource> open_camera_source(const std::string& spec, const CaptureOptions& options) {
#if HEADTRACK_HAVE_ARAVIS
  return open_aravis(spec, options);
#else
  (void)options;
  parse_camera_spec(spec);  // a malformed spec is reported as such
  throw io::InputError("input '" + spec +
                       "': this headtrack was built without Aravis (HEADTRACK_WITH_ARAVIS=OFF)");
#endif
}

}  // namespace headtrack::capture
