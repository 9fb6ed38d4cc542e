// The view's page: one static HTML document with its script and style inline, embedded in the binary
// (no internet resources, no build step). It asks /api/info once, then polls /api/state and draws the
// state's frame: both camera images (JPEG) with the windows over them, mode, confidence against both
// thresholds and the pyramid level, the top (x, z) and side (y, z) views of the position with the last
// seconds' trail and the rig's shared view, latency per stage, frame counts. A recording (review mode)
// gets a frame slider and play/pause; training (`train --view`, info mode "train") the images with the
// seed ellipse, the phase and the progress of recording and training instead of the tracking panels.
//
// Colours the browser test looks for (tests/view): the left image's frame rgb(70,90,140), the right's
// rgb(70,140,90), the face window pure green #00ff00 drawn last, 2 px wide, on whole pixels.
#pragma once

#include <string_view>

namespace headtrack::engine::view {

std::string_view page_html();

}  // namespace headtrack::engine::view
