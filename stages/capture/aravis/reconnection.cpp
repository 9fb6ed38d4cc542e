// AravisSource: a camera that goes silent or loses its control channel is closed (off the reading thread)
// and looked for again on the prober thread; what it finds is configured here as before (the same region
// included) and pairing resumes, without a restart of the other camera.
#include <arv.h>

#include <mutex>
#include <utility>

#include "capture/aravis/aravis_source.hpp"
#include "capture/aravis/aravis_util.hpp"
#include "capture/aravis/camera.hpp"
#include "capture/aravis/janitor.hpp"

namespace headtrack::capture {

void AravisSource::mark_lost(Side side, const std::string& why) {
  AravisCamera& c = *cams_[static_cast<int>(side)];
  pairer_.clear(side, FrameDrop::kUnpaired, dropped_);
  if (n_cameras() == 2)
    pairer_.clear(static_cast<Side>(1 - static_cast<int>(side)), FrameDrop::kPartnerLost, dropped_);
  give_back(dropped_);
  if (newest_sbs_ != nullptr) {
    count_drop(FrameDrop::kUnpaired);
    arv_stream_push_buffer(c.stream, static_cast<ArvBuffer*>(newest_sbs_));
    newest_sbs_ = nullptr;
  }
  c.close(false);
  c.stats->connected = false;
  c.stats->disconnects++;
  const bool named = why == "control channel lost" || why.rfind("no frame for ", 0) == 0;
  c.stats->disconnects_by_cause[named ? why : "error"]++;
  c.stats->last_error = why;
  c.last_attempt_ns = steady_ns();
  trigger_outstanding_ = false;
}

void AravisSource::service_connections(int64_t now_ns) {
  const int64_t lost_after = int64_t{options_.lost_after_ms} * 1'000'000;
  const int64_t retry_every = int64_t{options_.reconnect_every_ms} * 1'000'000;
  for (int i = 0; i < n_cameras(); ++i) {
    AravisCamera& c = *cams_[i];
    c.stats->refused_packets = c.refused_packets();
    if (c.connected()) {
      if (c.stream_priority.load() < 0 && c.stats->last_error.empty())
        c.stats->last_error = "its stream thread was refused SCHED_FIFO priority " +
                              std::to_string(-c.stream_priority.load()) + " (needs root or CAP_SYS_NICE)";
      if (c.control_lost.load())
        mark_lost(static_cast<Side>(i), "control channel lost");
      else if (now_ns - c.last_buffer_ns > lost_after)
        mark_lost(static_cast<Side>(i), "no frame for " + std::to_string(options_.lost_after_ms) + " ms");
      continue;
    }
    // Looking for it happens on the prober thread; configuring what it found happens here.
    ArvCamera* found = nullptr;
    {
      std::lock_guard<std::mutex> lock(c.probe->mutex);
      if (c.probe->in_flight) continue;
      found = std::exchange(c.probe->camera, nullptr);
      if (found != nullptr) {
        c.open_id = c.probe->open_id;
        c.stats->address = c.probe->address;
      } else if (!c.probe->error.empty()) {
        c.stats->last_error = std::exchange(c.probe->error, std::string());
      }
    }
    if (found == nullptr) {
      if (now_ns - c.last_attempt_ns < retry_every) continue;
      c.last_attempt_ns = now_ns;
      {
        std::lock_guard<std::mutex> lock(c.probe->mutex);
        c.probe->in_flight = true;
      }
      prober_->post([slot = c.probe, name = c.name] {
        std::string open_id, address, error;
        ArvCamera* cam = nullptr;
        try {
          cam = AravisCamera::open_by_name(name, open_id, address);
        } catch (const CameraError& e) {
          error = e.what();
        }
        std::lock_guard<std::mutex> lock(slot->mutex);
        slot->camera = cam;
        slot->open_id = open_id;
        slot->address = address;
        slot->error = error;
        slot->in_flight = false;
      });
      continue;
    }
    try {
      c.adopt(found, options_);
      const cv::Size expected = spec_.layout == CameraSpec::Layout::kPair
                                    ? frame_size_
                                    : cv::Size(2 * frame_size_.width, frame_size_.height);
      if (c.full != expected) {
        c.close(true);
        throw CameraError("came back with another frame size");
      }
      c.stats->connected = true;
      c.stats->reconnects++;
      c.stats->last_error.clear();
    } catch (const CameraError& e) {
      c.stats->last_error = e.what();
    }
    c.last_attempt_ns = steady_ns();
    if (c.connected() && options_.roi_fps > 0) {
      // It came back at the full-frame rate with its region: both cameras to the rate that calls for.
      bool stopped[2] = {false, false};
      set_rate(stopped);
      restart(stopped);
      note_setting();
    }
  }
}

}  // namespace headtrack::capture
