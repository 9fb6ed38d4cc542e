// Taking the background snapshot (thesis 5.2 (6)): the mean of frames with nobody in view, after the
// front end (corrected and rectified as tracking sees them), which also averages the sensor noise away.
#pragma once

#include <functional>

#include "io/frame_source.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"

namespace headtrack::track {

// Averages up to `frames` frames of the source. Throws io::InputError when the source has none.
Background take_background(io::FrameSource& source, Rig& rig, int frames,
                           const std::function<void(int done, int total)>& progress = {});

}  // namespace headtrack::track
