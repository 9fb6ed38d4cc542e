#include "capture/aravis/aravis_source.hpp"

#include <arv.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <thread>
#include <utility>

#include "capture/aravis/aravis_util.hpp"
#include "capture/aravis/buffer_lending.hpp"
#include "capture/aravis/camera.hpp"
#include "capture/aravis/janitor.hpp"
#include "capture/backend.hpp"

namespace headtrack::capture {

AravisSource::AravisSource(const CameraSpec& spec, const CaptureOptions& options)
    : spec_(spec), options_(options), pairer_(0, static_cast<size_t>(std::max(2, options.buffers / 2))) {
  if (options_.fps <= 0) throw io::InputError("camera input: the frame rate must be positive");
  if (!(options_.roi_fps >= 0))
    throw RegionRateError("camera input: the region frame rate must be 0 (off) or positive, not " +
                          fmt_num(options_.roi_fps));
  if (options_.roi_fps > 0 && spec.layout == CameraSpec::Layout::kSideBySide)
    throw RegionRateError(
        "camera '" + spec.left +
        "': a side-by-side camera has no per-side region of interest, so no region frame rate");
  if (options_.roi_fps > 0 && options_.trigger == TriggerMode::kSoftware)
    throw RegionRateError(
        "camera input: a region frame rate needs free-running cameras (with the software trigger the reads "
        "set the pace)");
  reaper_ = std::make_unique<Janitor>();
  prober_ = std::make_unique<Janitor>();
  const std::string names[2] = {spec.left, spec.right};
  for (int i = 0; i < n_cameras(); ++i) {
    cams_[i] = std::make_unique<AravisCamera>();
    cams_[i]->reaper = reaper_.get();
    cams_[i]->name = names[i];
    cams_[i]->stats = &stats_.cameras[static_cast<size_t>(i)];
    cams_[i]->stats->name = names[i];
  }
  for (int i = 0; i < n_cameras(); ++i) {
    AravisCamera& c = *cams_[i];
    try {
      c.open(options_);
    } catch (const RegionRateRefused& e) {
      for (int j = 0; j < n_cameras(); ++j) cams_[j]->close(true);
      throw RegionRateError("camera '" + c.name + "': " + e.what());
    } catch (const CameraError& e) {
      for (int j = 0; j < n_cameras(); ++j) cams_[j]->close(true);
      throw io::InputError("camera '" + c.name + "': " + e.what());
    }
    c.stats->connected = true;
  }
  frame_size_ = cams_[0]->full;
  if (spec_.layout == CameraSpec::Layout::kSideBySide) {
    if (frame_size_.width % 2 != 0) {
      cams_[0]->close(true);
      throw io::InputError("camera '" + spec_.left + "': side-by-side frames need an even width, not " +
                           std::to_string(frame_size_.width));
    }
    frame_size_.width /= 2;
  } else if (cams_[1]->full != frame_size_) {
    const cv::Size a = cams_[0]->full, b = cams_[1]->full;
    for (int j = 0; j < 2; ++j) cams_[j]->close(true);
    throw io::InputError("cameras '" + spec_.left + "' (" + std::to_string(a.width) + "x" +
                         std::to_string(a.height) + ") and '" + spec_.right + "' (" +
                         std::to_string(b.width) + "x" + std::to_string(b.height) +
                         ") have different frame sizes");
  }
  fps_ = arv_camera_get_frame_rate(cams_[0]->camera, nullptr);
  const int64_t period_ns = static_cast<int64_t>(1e9 / options_.fps);
  pairer_ = TimestampPairer(options_.max_skew_ns > 0 ? options_.max_skew_ns : period_ns / 2,
                            static_cast<size_t>(std::max(2, options_.buffers / 2)));
  rates_.emplace(options_.fps, std::array<double, 2>{cams_[0]->rate, n_cameras() == 2 ? cams_[1]->rate : 0.0},
                 roi(Side::kLeft), n_cameras() == 2 ? roi(Side::kRight) : cv::Rect());
}

AravisSource::~AravisSource() {
  dropped_.clear();
  for (int i = 0; i < n_cameras(); ++i) pairer_.clear(static_cast<Side>(i), FrameDrop::kUnpaired, dropped_);
  give_back(dropped_);
  if (newest_sbs_ != nullptr) arv_stream_push_buffer(cams_[0]->stream, static_cast<ArvBuffer*>(newest_sbs_));
  newest_sbs_ = nullptr;
  for (int i = 0; i < n_cameras(); ++i) cams_[i]->close(cams_[i]->connected());
  prober_.reset();  // waits for an attempt to open that is under way
  reaper_.reset();  // waits for dead cameras to be closed
  for (int i = 0; i < n_cameras(); ++i)
    if (ArvCamera* c = std::exchange(cams_[i]->probe->camera, nullptr)) g_object_unref(c);
}

int AravisSource::n_cameras() const {
  return spec_.layout == CameraSpec::Layout::kPair ? 2 : 1;
}

cv::Size AravisSource::size() const {
  return frame_size_;
}
double AravisSource::fps() const {
  return fps_;
}
double AravisSource::current_fps() const {
  return rates_->present_rate();
}

std::string AravisSource::describe() const {
  return spec_.layout == CameraSpec::Layout::kPair ? "aravis:" + spec_.left + "," + spec_.right
                                                   : "aravis-sbs:" + spec_.left;
}

CaptureStats AravisSource::stats() const {
  CaptureStats s = stats_;
  rates_->fill(s);
  s.waiting = static_cast<int64_t>(pairer_.pending(Side::kLeft) + pairer_.pending(Side::kRight)) +
              (newest_sbs_ != nullptr ? 1 : 0);
  return s;
}

void AravisSource::set_region_feedback(RegionSource* feedback) {
  if (feedback != nullptr && spec_.layout == CameraSpec::Layout::kSideBySide)
    throw io::InputError("camera '" + spec_.left +
                         "': a side-by-side camera has no per-side region of interest");
  feedback_ = feedback;
}

cv::Rect AravisSource::roi(Side side) const {
  const AravisCamera& c = *cams_[static_cast<int>(side)];
  return c.roi.empty() ? cv::Rect({0, 0}, c.full) : c.roi;
}

void AravisSource::count_drop(FrameDrop reason, int64_t n) {
  stats_.dropped[static_cast<size_t>(reason)] += n;
}

void AravisSource::give_back(const std::vector<DroppedFrame>& dropped) {
  for (const auto& d : dropped) {
    count_drop(d.reason);
    auto* buffer = reinterpret_cast<ArvBuffer*>(d.frame.handle);  // NOLINT(performance-no-int-to-ptr)
    AravisCamera& c = *cams_[static_cast<int>(d.side)];
    if (c.stream != nullptr)
      arv_stream_push_buffer(c.stream, buffer);
    else
      g_object_unref(buffer);
  }
  dropped_.clear();
}

void AravisSource::take_buffer(AravisCamera& cam, Side side, void* raw, int64_t now_ns) {
  auto* buffer = static_cast<ArvBuffer*>(raw);
  cam.last_buffer_ns = now_ns;
  cam.stats->received++;
  const ArvBufferStatus status = arv_buffer_get_status(buffer);
  // The first buffer after a (re)start is never returned, whatever its status (so two triggered
  // cameras skip the same trigger's answer); a bad one is counted as incomplete below.
  if (cam.skip_frames > 0) {
    cam.skip_frames--;
    if (status == ARV_BUFFER_STATUS_SUCCESS) {
      count_drop(FrameDrop::kStartup);
      arv_stream_push_buffer(cam.stream, buffer);
      return;
    }
  }
  if (status != ARV_BUFFER_STATUS_SUCCESS) {
    cam.stats->incomplete++;
    cam.stats->incomplete_by_status[status_name(status)]++;
    count_drop(FrameDrop::kIncomplete);
    arv_stream_push_buffer(cam.stream, buffer);
    return;
  }
  if (arv_buffer_get_payload_type(buffer) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE ||
      arv_buffer_get_image_pixel_format(buffer) != ARV_PIXEL_FORMAT_MONO_8) {
    count_drop(FrameDrop::kBadFormat);
    arv_stream_push_buffer(cam.stream, buffer);
    return;
  }
  if (spec_.layout == CameraSpec::Layout::kSideBySide) {
    if (newest_sbs_ != nullptr) {  // a newer frame is here: the waiting one is stale
      count_drop(FrameDrop::kStale);
      arv_stream_push_buffer(cam.stream, static_cast<ArvBuffer*>(newest_sbs_));
    }
    newest_sbs_ = buffer;
    return;
  }
  const AravisCamera& other = *cams_[1 - static_cast<int>(side)];
  if (!other.connected()) {
    count_drop(FrameDrop::kPartnerLost);
    arv_stream_push_buffer(cam.stream, buffer);
    return;
  }
  int64_t ts = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  if (ts == 0) ts = static_cast<int64_t>(arv_buffer_get_system_timestamp(buffer));
  pairer_.push(side, {ts, reinterpret_cast<uintptr_t>(buffer)}, dropped_);
  give_back(dropped_);
}

void AravisSource::drain(AravisCamera& cam, Side side, int64_t now_ns) {
  while (cam.stream != nullptr) {
    ArvBuffer* b = arv_stream_try_pop_buffer(cam.stream);
    if (b == nullptr) break;
    take_buffer(cam, side, b, now_ns);
  }
}

void AravisSource::trigger_if_due(int64_t now_ns) {
  if (options_.trigger != TriggerMode::kSoftware) return;
  for (int i = 0; i < n_cameras(); ++i)
    if (!cams_[i]->connected()) return;
  // One trigger per pair; trigger again if the answers got lost.
  const int64_t retrigger_ns = std::max<int64_t>(static_cast<int64_t>(2e9 / options_.fps), 50'000'000);
  if (trigger_outstanding_ && now_ns - last_trigger_ns_ < retrigger_ns) return;
  for (int i = 0; i < n_cameras(); ++i) {
    GError* e = nullptr;
    arv_camera_software_trigger(cams_[i]->camera, &e);
    if (e != nullptr) {
      cams_[i]->stats->last_error = std::string("software trigger: ") + e->message;
      g_clear_error(&e);
    }
  }
  trigger_outstanding_ = true;
  last_trigger_ns_ = now_ns;
}

void AravisSource::wait_for_frames(int64_t deadline_ns) {
  const int64_t now = steady_ns();
  const int64_t slice_us = std::clamp<int64_t>((deadline_ns - now) / 1000, 0, 5000);
  // Wait on a camera that has nothing waiting: a pair needs a frame from it.
  for (int i = 0; i < n_cameras(); ++i) {
    AravisCamera& c = *cams_[i];
    if (!c.connected() || (n_cameras() == 2 && pairer_.pending(static_cast<Side>(i)) > 0)) continue;
    ArvBuffer* b = arv_stream_timeout_pop_buffer(c.stream, static_cast<guint64>(slice_us));
    if (b != nullptr) take_buffer(c, static_cast<Side>(i), b, steady_ns());
    return;
  }
  std::this_thread::sleep_for(std::chrono::microseconds(std::max<int64_t>(slice_us, 100)));
}

bool AravisSource::deliver_pair(const FramePair& pair, cv::Mat& left, cv::Mat& right, io::FrameInfo& info) {
  // The pairer holds the buffers as opaque handles (it is tested without Aravis).
  auto* lb = reinterpret_cast<ArvBuffer*>(pair.left.handle);   // NOLINT(performance-no-int-to-ptr)
  auto* rb = reinterpret_cast<ArvBuffer*>(pair.right.handle);  // NOLINT(performance-no-int-to-ptr)
  CapturedPairInfo pi;
  // Full frames go to the graph without a copy (the buffer is lent, see Lending); regions are copied into
  // a full-frame image at their place.
  bool lent_left = false, lent_right = false;
  const bool ok = take_pixels(lb, *cams_[0], left, pi.left_roi, lent_left) &&
                  take_pixels(rb, *cams_[1], right, pi.right_roi, lent_right);
  if (ok) {
    info.frame_id = next_frame_id_++;
    info.left_timestamp_ns = pair.left.timestamp_ns;
    info.right_timestamp_ns = pair.right.timestamp_ns;
    pi.left_arrival_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(lb));
    pi.right_arrival_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(rb));
    if (pi.left_arrival_ns > 0 && pi.right_arrival_ns > 0)
      info.arrival_steady_ns = arrival_on_steady(std::max(pi.left_arrival_ns, pi.right_arrival_ns));
    pi.left_camera_frame = arv_buffer_get_frame_id(lb);
    pi.right_camera_frame = arv_buffer_get_frame_id(rb);
    pi.ready_steady_ns = steady_ns();
    last_pair_ = pi;
    stats_.paired++;
    const cv::Rect full({0, 0}, frame_size_);
    if (pi.left_roi != full || pi.right_roi != full) stats_.windowed_pairs++;
    rates_->count_pair(pi.left_roi, pi.right_roi);
  } else {
    count_drop(FrameDrop::kBadFormat, 2);
  }
  if (!lent_left) arv_stream_push_buffer(cams_[0]->stream, lb);
  if (!lent_right) arv_stream_push_buffer(cams_[1]->stream, rb);
  if (ok) {
    stats_.lent += (lent_left ? 1 : 0) + (lent_right ? 1 : 0);
    stats_.copied += (lent_left ? 0 : 1) + (lent_right ? 0 : 1);
  }
  return ok;
}

bool AravisSource::take_pixels(void* raw, AravisCamera& c, cv::Mat& out, cv::Rect& region, bool& lent) {
  auto* b = static_cast<ArvBuffer*>(raw);
  lent = false;
  const BufferImage im = image_of(b);
  const bool whole = im.x == 0 && im.y == 0 && im.w == frame_size_.width && im.h == frame_size_.height &&
                     im.x_padding == 0 && im.complete() && c.lending != nullptr;
  if (!whole) return copy_region(im, out, frame_size_, -1, region);
  out = lend(b, im.data, frame_size_, c.lending);  // the Mat it held before is released (its buffer back)
  region = cv::Rect({0, 0}, frame_size_);
  lent = true;
  return true;
}

bool AravisSource::deliver_side_by_side(void* raw, cv::Mat& left, cv::Mat& right, io::FrameInfo& info) {
  auto* b = static_cast<ArvBuffer*>(raw);
  CapturedPairInfo pi;
  const BufferImage im = image_of(b);
  const bool ok = copy_region(im, left, frame_size_, 0, pi.left_roi) &&
                  copy_region(im, right, frame_size_, 1, pi.right_roi);
  if (ok) {
    int64_t ts = static_cast<int64_t>(arv_buffer_get_timestamp(b));
    if (ts == 0) ts = static_cast<int64_t>(arv_buffer_get_system_timestamp(b));
    info.frame_id = next_frame_id_++;
    info.left_timestamp_ns = info.right_timestamp_ns = ts;
    pi.left_arrival_ns = pi.right_arrival_ns = static_cast<int64_t>(arv_buffer_get_system_timestamp(b));
    if (pi.left_arrival_ns > 0) info.arrival_steady_ns = arrival_on_steady(pi.left_arrival_ns);
    pi.left_camera_frame = pi.right_camera_frame = arv_buffer_get_frame_id(b);
    pi.ready_steady_ns = steady_ns();
    last_pair_ = pi;
    stats_.paired++;
    stats_.copied += 2;       // the halves of one buffer: copied out (a strided view would pin it twice)
    rates_->count_present();  // one camera, no regions: its rate never changes
  } else {
    count_drop(FrameDrop::kBadFormat);
  }
  arv_stream_push_buffer(cams_[0]->stream, b);
  return ok;
}

AravisSource::PollResult AravisSource::poll_until(cv::Mat& left, cv::Mat& right, io::FrameInfo& info,
                                                  int64_t deadline_ns) {
  // Nobody watched the cameras since the last call: don't count that time as silence.
  const int64_t start = steady_ns();
  if (start - last_poll_end_ns_ > int64_t{options_.lost_after_ms} * 1'000'000 / 2)
    for (int i = 0; i < n_cameras(); ++i)
      cams_[i]->last_buffer_ns = std::max(cams_[i]->last_buffer_ns, start);
  struct EndStamp {
    int64_t& t;
    ~EndStamp() { t = steady_ns(); }
  } end_stamp{last_poll_end_ns_};

  // The tracker asked for other regions: applied here, the one thread that talks to the cameras.
  if (feedback_ != nullptr) {
    if (const auto regions = feedback_->take()) set_rois(regions->left, regions->right);
  }

  while (!stop_.load()) {
    const int64_t now = steady_ns();
    for (int i = 0; i < n_cameras(); ++i) drain(*cams_[i], static_cast<Side>(i), now);
    service_connections(now);
    trigger_if_due(now);
    if (spec_.layout == CameraSpec::Layout::kSideBySide) {
      if (newest_sbs_ != nullptr) {
        void* b = newest_sbs_;
        newest_sbs_ = nullptr;
        if (deliver_side_by_side(b, left, right, info)) return PollResult::kPair;
      }
    } else {
      const auto pair = pairer_.take(dropped_);
      give_back(dropped_);
      if (pair && deliver_pair(*pair, left, right, info)) {
        trigger_outstanding_ = false;
        return PollResult::kPair;
      }
    }
    if (steady_ns() >= deadline_ns) break;
    wait_for_frames(deadline_ns);
  }
  return PollResult::kTimeout;
}

AravisSource::PollResult AravisSource::poll(cv::Mat& left, cv::Mat& right, io::FrameInfo& info,
                                            int timeout_ms) {
  return poll_until(left, right, info, steady_ns() + int64_t{std::max(0, timeout_ms)} * 1'000'000);
}

bool AravisSource::read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) {
  while (!stop_.load())
    if (poll(left, right, info, 100) == PollResult::kPair) return true;
  return false;
}

std::unique_ptr<AravisSource> open_aravis(const std::string& spec, const CaptureOptions& options) {
  return std::make_unique<AravisSource>(parse_camera_spec(spec), options);
}

// aravis:LEFT,RIGHT and aravis-sbs:CAM (capture/backend.hpp).
const BackendRegistration kRegistration{
    {"aravis", "GigE Vision and USB3 Vision cameras through Aravis 0.8 (by IPv4 address, id or serial)", true,
     [](const CameraSpec& spec, const CaptureOptions& options) -> std::unique_ptr<LiveSource> {
       return std::make_unique<AravisSource>(spec, options);
     }}};

}  // namespace headtrack::capture
