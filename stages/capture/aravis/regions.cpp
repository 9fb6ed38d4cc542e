// AravisSource: applying regions of interest (moves while streaming, other changes with a restart) and
// the frame rate that goes with them (region_policy.hpp holds the rules).
#include <arv.h>

#include <array>
#include <cstring>
#include <optional>

#include "capture/aravis/aravis_source.hpp"
#include "capture/aravis/aravis_util.hpp"
#include "capture/aravis/camera.hpp"

namespace headtrack::capture {

void AravisSource::set_roi(Side side, const cv::Rect& roi) {
  if (spec_.layout == CameraSpec::Layout::kSideBySide)
    throw io::InputError("camera '" + spec_.left +
                         "': a side-by-side camera has no per-side region of interest");
  cv::Rect wanted[2] = {this->roi(Side::kLeft), this->roi(Side::kRight)};
  wanted[static_cast<int>(side)] = roi;
  set_rois(wanted[0], wanted[1]);
}

void AravisSource::set_rois(const cv::Rect& left, const cv::Rect& right) {
  if (spec_.layout == CameraSpec::Layout::kSideBySide)
    throw io::InputError("camera '" + spec_.left +
                         "': a side-by-side camera has no per-side region of interest");
  const cv::Rect wanted[2] = {left, right};
  for (int i = 0; i < 2; ++i) {
    const cv::Rect& r = wanted[i];
    if (r.width <= 0 || r.height <= 0 || (r & cv::Rect({0, 0}, frame_size_)) != r)
      throw io::InputError("camera '" + cams_[i]->name + "': region of interest " + std::to_string(r.width) +
                           "x" + std::to_string(r.height) + "+" + std::to_string(r.x) + "+" +
                           std::to_string(r.y) + " of the " + (i == 0 ? "left" : "right") +
                           " camera is not inside its " + std::to_string(frame_size_.width) + "x" +
                           std::to_string(frame_size_.height) + " frame");
  }
  apply_regions(wanted);
}

void AravisSource::apply_regions(const cv::Rect (&wanted)[2]) {
  bool stopped[2] = {false, false};
  bool changed = false;
  bool only_moves = true;  // every change a move made while streaming: the rate stays as it is
  bool done[2] = {false, false};
  // Moves first, while both cameras stream: checked on both, then each offset written on both one after
  // the other, so the two take their new offsets close together (on the same frame where the writes
  // fit between two frames). Frames already in flight keep the region they were read with (each buffer
  // carries its own), so a pair may hold one half read before a move and one after: each half is right
  // where it is.
  std::optional<cv::Point> to[2];
  for (int i = 0; i < 2; ++i) {
    AravisCamera& c = *cams_[i];
    if (wanted[i] == roi(static_cast<Side>(i)) || !c.connected()) continue;
    to[i] = c.move_target(wanted[i]);
    if (!to[i]) continue;
    if (*to[i] == c.roi.tl()) {  // already there (the camera's increments)
      done[i] = true;
      to[i].reset();
      continue;
    }
    try {
      c.check_move(*to[i]);
    } catch (const MoveRefused& e) {
      refuse_moves(i, e.what());
      to[i].reset();
    }
  }
  for (const char* feature : {"OffsetX", "OffsetY"}) {
    const bool x = std::strcmp(feature, "OffsetX") == 0;
    for (int i = 0; i < 2; ++i) {
      AravisCamera& c = *cams_[i];
      if (!to[i] || (x ? to[i]->x == c.roi.x : to[i]->y == c.roi.y)) continue;
      try {
        c.write_offset(feature, x ? to[i]->x : to[i]->y);
      } catch (const MoveRefused& e) {
        refuse_moves(i, e.what());
        to[i].reset();
      }
    }
  }
  for (int i = 0; i < 2; ++i) {
    if (!to[i]) continue;
    try {
      cams_[i]->finish_move(*to[i]);
      stats_.region_changes++;
      stats_.region_moves++;
      changed = true;
      done[i] = true;
    } catch (const MoveRefused& e) {
      refuse_moves(i, e.what());
    }
  }

  for (int i = 0; i < 2; ++i) {
    AravisCamera& c = *cams_[i];
    const auto side = static_cast<Side>(i);
    if (done[i] || wanted[i] == roi(side)) continue;
    changed = true;
    only_moves = false;
    if (!c.connected()) {  // applied when it comes back
      c.roi = wanted[i];
      continue;
    }
    try {
      GError* e = nullptr;
      // A new size (or a camera that takes no moves while streaming): stop, change, start. Frames
      // already taken keep the region they were read with (each buffer carries it).
      arv_camera_stop_acquisition(c.camera, &e);
      check(e, "cannot stop acquisition to change the region");
      stopped[i] = true;
      c.set_region(wanted[i]);
      stats_.region_changes++;
    } catch (const CameraError& e) {
      c.roi = wanted[i];
      stopped[i] = false;
      mark_lost(side, e.what());
    }
  }
  if (!changed) return;
  if (!only_moves) set_rate(stopped);  // a move keeps the sizes, so the rate bounds and the rate
  restart(stopped);
  note_setting();
}

void AravisSource::refuse_moves(int camera, const std::string& why) {
  AravisCamera& c = *cams_[camera];
  c.moves_while_streaming = false;
  if (options_.log)
    options_.log("capture: camera '" + c.name + "' takes no region move while it streams (" + why +
                 "): its regions change with acquisition stopped and restarted from now on");
}

void AravisSource::note_setting() {
  rates_->note_regions(roi(Side::kLeft), roi(Side::kRight));
}

void AravisSource::set_rate(bool (&stopped)[2]) {
  if (options_.roi_fps <= 0) return;  // the full-frame rate throughout
  const cv::Rect full({0, 0}, frame_size_);
  const bool windowed = roi(Side::kLeft) != full || roi(Side::kRight) != full;
  std::array<std::optional<double>, 2> bound;
  if (windowed) {
    for (int i = 0; i < 2; ++i) {
      AravisCamera& c = *cams_[i];
      if (!c.connected()) continue;
      try {
        bound[static_cast<size_t>(i)] = c.rate_upper_bound();  // read after its region was set
      } catch (const CameraError& e) {
        stopped[i] = false;
        mark_lost(static_cast<Side>(i), e.what());
      }
    }
  }
  const double asked = region_rate(windowed, options_.fps, options_.roi_fps, bound);
  std::array<bool, 2> set{false, false};
  for (int i = 0; i < 2; ++i) {
    AravisCamera& c = *cams_[i];
    if (!c.connected() || c.asked_rate == asked) continue;
    try {
      if (!stopped[i]) {
        GError* e = nullptr;
        arv_camera_stop_acquisition(c.camera, &e);
        check(e, "cannot stop acquisition to change the frame rate");
        stopped[i] = true;
      }
      c.set_rate(asked);
      set[static_cast<size_t>(i)] = true;
    } catch (const CameraError& e) {
      stopped[i] = false;
      mark_lost(static_cast<Side>(i), e.what());
    }
  }
  if (!set[0] && !set[1]) return;
  // One entry per rate asked; the last values each camera took (a connected camera not set now keeps
  // the rate it took before, which is this one).
  rates_->set_rate(asked, {cams_[0]->rate, cams_[1]->rate}, {cams_[0]->connected(), cams_[1]->connected()});
  if (options_.max_skew_ns <= 0) pairer_.set_max_skew(static_cast<int64_t>(0.5e9 / asked));

  if (options_.log) {
    std::string why = windowed ? "region rate " + fmt_num(options_.roi_fps) + " fps" : "full frame";
    if (windowed)
      why += ", upper bounds at the new regions " + fmt_num(bound[0].value_or(0)) + " / " +
             fmt_num(bound[1].value_or(0)) + " fps";
    options_.log("capture: frame rate " + fmt_num(asked) + " fps asked (" + why + "), cameras took " +
                 fmt_num(cams_[0]->rate) + " / " + fmt_num(cams_[1]->rate) + " fps");
  }
}

void AravisSource::restart(bool (&stopped)[2]) {
  for (int i = 0; i < 2; ++i) {
    AravisCamera& c = *cams_[i];
    if (!stopped[i] || !c.connected()) continue;
    try {
      GError* e = nullptr;
      stats_.restarts++;
      arv_camera_start_acquisition(c.camera, &e);
      check(e, "cannot restart acquisition after changing the region");
      c.last_buffer_ns = steady_ns();
      c.skip_frames = 1;
      trigger_outstanding_ = false;
    } catch (const CameraError& e) {
      mark_lost(static_cast<Side>(i), e.what());
    }
    stopped[i] = false;
  }
}

}  // namespace headtrack::capture
