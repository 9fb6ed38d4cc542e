#include "capture/aravis/aravis_source.hpp"

#include <arpa/inet.h>
#include <arv.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

#include "base/realtime.hpp"
#include "capture/backend.hpp"

namespace headtrack::capture {

namespace {

int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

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

// "" if `feature` of `camera` can be written now (present, available, not locked, not read-only), else
// why not. Checked while the camera streams: GenICam features may be locked during acquisition.
std::string why_not_writable(ArvCamera* camera, const char* feature) {
  ArvGcNode* node = arv_device_get_feature(arv_camera_get_device(camera), feature);
  if (node == nullptr || !ARV_IS_GC_FEATURE_NODE(node)) return std::string("it has no ") + feature;
  auto* f = ARV_GC_FEATURE_NODE(node);
  GError* e = nullptr;
  const bool available = arv_gc_feature_node_is_available(f, &e) != 0;
  const bool locked = e == nullptr && arv_gc_feature_node_is_locked(f, &e) != 0;
  if (e != nullptr) {
    std::string m = std::string("cannot tell whether ") + feature + " is writable: " + e->message;
    g_clear_error(&e);
    return m;
  }
  if (!available) return std::string(feature) + " is not available";
  if (locked) return std::string(feature) + " is locked while it streams";
  if (arv_gc_feature_node_get_actual_access_mode(f) == ARV_GC_ACCESS_MODE_RO)
    return std::string(feature) + " is read-only";
  return "";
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

bool is_ipv4_address(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

// What to pass to arv_camera_new for a camera named by address, id or serial. A GigE Vision camera is
// opened by its address: opened by id, discovery may go through another interface and the stream be
// sent to an address where nothing listens (NOTES.md).
std::string resolve_camera(const std::string& name, std::string& address) {
  if (is_ipv4_address(name)) {
    address = name;
    return name;
  }
  // Aravis's device list is global: one thread at a time (the prober resolves too), and one
  // discovery (about 1 s) serves the lookups that follow within a second.
  static std::mutex list_mutex;
  static int64_t listed_at_ns = 0;
  std::lock_guard<std::mutex> lock(list_mutex);
  if (listed_at_ns == 0 || steady_ns() - listed_at_ns > 1'000'000'000) {
    arv_update_device_list();
    listed_at_ns = steady_ns();
  }
  const unsigned n = arv_get_n_devices();
  std::string seen;
  for (unsigned i = 0; i < n; ++i) {
    const char* id = arv_get_device_id(i);
    const char* serial = arv_get_device_serial_nbr(i);
    const char* addr = arv_get_device_address(i);
    const char* protocol = arv_get_device_protocol(i);
    if (id != nullptr) seen += std::string(seen.empty() ? "" : ", ") + id;
    const bool match = (id != nullptr && name == id) || (serial != nullptr && name == serial);
    if (!match) continue;
    if (protocol != nullptr && std::string(protocol) == "GigEVision" && addr != nullptr &&
        is_ipv4_address(addr)) {
      address = addr;
      return addr;
    }
    address = addr != nullptr ? addr : "";
    return id;
  }
  throw CameraError("not found (no address, device id or serial number matches; Aravis sees " +
                    (seen.empty() ? std::string("no camera") : seen) + ")");
}

// Runs on the stream thread. Only its start is used (to raise its priority); it returns at once for
// every buffer, so the thread still only receives, pushes and pops.
extern "C" void on_stream_event(void* user_data, ArvStreamCallbackType type, ArvBuffer*) {
  if (type != ARV_STREAM_CALLBACK_TYPE_INIT) return;
  auto* priority = static_cast<std::atomic<int>*>(user_data);
  const int wanted = priority->load();
  if (wanted > 0 && !base::make_realtime(wanted))
    priority->store(-wanted);  // refused: reported by the reader
}

extern "C" void on_control_lost(ArvDevice*, gpointer flag) {
  // Runs on Aravis's heartbeat thread: only raise the flag, poll() does the rest.
  static_cast<std::atomic<bool>*>(flag)->store(true);
}

}  // namespace

// A helper thread for the Aravis calls that wait for seconds on a camera that is gone: opening an
// address nobody answers (2.5 s here), closing the stream and the device of a dead camera (their
// control packets time out, 7.5 s). Jobs run in order; each one works on objects no other thread
// touches (Aravis objects are not thread-safe), so the reading thread never waits on them.
class AravisSource::Janitor {
 public:
  Janitor() : thread_([this] { run(); }) {}
  ~Janitor() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();  // finishes what was posted
  }
  Janitor(const Janitor&) = delete;
  Janitor& operator=(const Janitor&) = delete;

  void post(std::function<void()> job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    wake_.notify_one();
  }

 private:
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (jobs_.empty()) return;
      auto job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      job();
      lock.lock();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::thread thread_;
};

// The answer of a background attempt to open a lost camera.
struct ProbeSlot {
  std::mutex mutex;
  bool in_flight = false;
  ArvCamera* camera = nullptr;  // opened, not yet configured; handed to the reading thread
  std::string open_id;
  std::string address;
  std::string error;
};

// Lending a buffer's pixels to the graph without a copy (a full-frame Mono8 buffer without padding: the
// layout of the frames the engine takes). The cv::Mat's UMatData names the buffer and the camera's
// Lending; when the last Mat that refers to it is released (on whatever thread: a graph worker), the
// buffer goes back to its stream (arv_stream_push_buffer only queues it), or is freed if the stream was
// closed meanwhile (a reconnect, the end of the run): close() takes the lock and forgets the stream.
struct Lending {
  std::mutex mutex;
  ArvStream* stream = nullptr;  // not owned; nullptr once the camera's stream is closed
};

class BufferLender final : public cv::MatAllocator {
 public:
  // A Mat that later needs new memory (create() with another size) gets OpenCV's own.
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step, cv::AccessFlag flags,
                         cv::UMatUsageFlags usage) const override {
    return cv::Mat::getDefaultAllocator()->allocate(dims, sizes, type, data, step, flags, usage);
  }
  bool allocate(cv::UMatData* u, cv::AccessFlag access, cv::UMatUsageFlags usage) const override {
    return cv::Mat::getDefaultAllocator()->allocate(u, access, usage);
  }
  void deallocate(cv::UMatData* u) const override {
    if (u == nullptr) return;
    auto* buffer = static_cast<ArvBuffer*>(u->handle);
    auto* lending = static_cast<std::shared_ptr<Lending>*>(u->userdata);
    {
      std::lock_guard<std::mutex> lock((*lending)->mutex);
      if ((*lending)->stream != nullptr)
        arv_stream_push_buffer((*lending)->stream, buffer);
      else
        g_object_unref(buffer);
    }
    delete lending;
    delete u;
  }

  // OpenCV keeps allocators as non-const pointers; this one has no state.
  static BufferLender& instance() {
    static BufferLender lender;
    return lender;
  }
};

// `buffer`'s pixels as a Mat that owns the buffer until its last reference goes.
cv::Mat lend(ArvBuffer* buffer, const uint8_t* data, cv::Size size, const std::shared_ptr<Lending>& lending) {
  cv::Mat m(size, CV_8UC1, const_cast<uint8_t*>(data), static_cast<size_t>(size.width));
  auto* u = new cv::UMatData(&BufferLender::instance());
  u->data = u->origdata = m.data;
  u->size = static_cast<size_t>(size.width) * static_cast<size_t>(size.height);
  u->flags = cv::UMatData::USER_ALLOCATED;
  u->handle = buffer;
  u->userdata = new std::shared_ptr<Lending>(lending);
  u->refcount = 1;
  m.u = u;
  m.allocator = &BufferLender::instance();
  return m;
}

struct AravisSource::Camera {
  std::string name;     // as given
  std::string open_id;  // what arv_camera_new gets
  ArvCamera* camera = nullptr;
  ArvStream* stream = nullptr;
  std::shared_ptr<Lending> lending;  // the stream's buffers lent to the graph (see Lending)
  gulong lost_handler = 0;
  std::atomic<bool> control_lost{false};
  int skip_frames = 0;                  // frames still to drop as kStartup after acquisition (re)started
  std::atomic<int> stream_priority{0};  // the stream thread's SCHED_FIFO priority; < 0: it was refused
  int64_t last_buffer_ns = 0;           // last buffer popped (or start of streaming)
  int64_t last_attempt_ns = 0;          // last attempt to (re)open
  cv::Rect roi;                         // wanted region, empty: full frame
  cv::Size offset_increment{1, 1};      // OffsetX / OffsetY steps it takes
  cv::Size size_increment{1, 1};        // Width / Height steps it takes
  // Region moves (same size, new offsets) are written while it streams until it refuses one; then
  // they stop and restart it like any other change (kept across reconnects: the same camera).
  bool moves_while_streaming = true;
  double rate = 0;        // the frame rate it said it runs at, the last time it was set
  double asked_rate = 0;  // the frame rate last asked of it
  cv::Size full;          // full frame of the camera as it reports it
  CameraStats* stats = nullptr;
  Janitor* reaper = nullptr;  // closes a dead camera's objects off the reading thread
  std::shared_ptr<ProbeSlot> probe = std::make_shared<ProbeSlot>();

  bool connected() const { return stream != nullptr; }

  // Opens the camera by name: resolve, arv_camera_new (both may wait seconds if it is not there).
  static ArvCamera* open_by_name(const std::string& name, std::string& open_id, std::string& address) {
    GError* e = nullptr;
    open_id = resolve_camera(name, address);
    ArvCamera* cam = arv_camera_new(open_id.c_str(), &e);
    if (cam == nullptr) {
      std::string m = e != nullptr ? e->message : "unknown error";
      g_clear_error(&e);
      throw CameraError("cannot open" + (address.empty() ? "" : " " + address) + ": " + m);
    }
    return cam;
  }

  void open(const CaptureOptions& o) { adopt(open_by_name(name, open_id, stats->address), o); }

  // Configures and starts a camera just opened; on failure closes it and throws.
  void adopt(ArvCamera* opened, const CaptureOptions& o) {
    camera = opened;
    try {
      configure(o);
    } catch (...) {
      close(false);
      throw;
    }
  }

  void configure(const CaptureOptions& o) {
    GError* e = nullptr;
    arv_camera_stop_acquisition(camera, nullptr);

    // Mono8, checked against what the camera offers and read back.
    guint n = 0;
    const char** names = arv_camera_dup_available_pixel_formats_as_strings(camera, &n, &e);
    check(e, "cannot list pixel formats");
    std::string offered;
    bool has_mono8 = false;
    for (guint i = 0; i < n; ++i) {
      offered += std::string(i ? ", " : "") + names[i];
      has_mono8 = has_mono8 || std::string(names[i]) == "Mono8";
    }
    g_free(names);
    if (!has_mono8)
      throw CameraError("refuses Mono8 (it offers " + (offered.empty() ? "none" : offered) + ")");
    arv_camera_set_pixel_format(camera, ARV_PIXEL_FORMAT_MONO_8, &e);
    check(e, "refuses Mono8");
    if (arv_camera_get_pixel_format(camera, nullptr) != ARV_PIXEL_FORMAT_MONO_8)
      throw CameraError("refuses Mono8 (it kept another pixel format)");

    // The full frame: the largest width and height at offset 0.
    gint wmin = 0, wmax = 0, hmin = 0, hmax = 0;
    arv_camera_get_width_bounds(camera, &wmin, &wmax, &e);
    check(e, "cannot read its width range");
    arv_camera_get_height_bounds(camera, &hmin, &hmax, &e);
    check(e, "cannot read its height range");
    full = cv::Size(wmax, hmax);

    // The frame rate (set it before the trigger: setting a rate may switch triggers off).
    if (!arv_camera_is_frame_rate_available(camera, nullptr)) throw CameraError("has no frame rate control");
    if (o.roi_fps > 0) {
      // The region rate must be possible at some region: the highest rate is at the smallest one.
      arv_camera_set_region(camera, 0, 0, wmin, hmin, &e);
      check(e, "refuses its smallest region " + std::to_string(wmin) + "x" + std::to_string(hmin));
      double slo = 0, shi = 0;
      arv_camera_get_frame_rate_bounds(camera, &slo, &shi, &e);
      check(e, "cannot read its frame rate range");
      if (o.roi_fps < slo || o.roi_fps > shi)
        throw RegionRateRefused("refuses the region frame rate " + fmt_num(o.roi_fps) +
                                " fps (its range is " + fmt_num(slo) + " to " + fmt_num(shi) +
                                " fps even at its smallest region, " + std::to_string(wmin) + "x" +
                                std::to_string(hmin) + ")");
    }
    // The full-frame rate is checked against the bounds at the full frame.
    arv_camera_set_region(camera, 0, 0, full.width, full.height, &e);
    check(e, "cannot read its full frame");
    double lo = 0, hi = 0;
    arv_camera_get_frame_rate_bounds(camera, &lo, &hi, &e);
    check(e, "cannot read its frame rate range");
    if (o.fps < lo || o.fps > hi)
      throw CameraError(fmt_rate("refuses", o.fps) + " (its range is " + fmt_num(lo) + " to " + fmt_num(hi) +
                        " fps)");
    arv_camera_set_frame_rate(camera, o.fps, &e);
    check(e, fmt_rate("refuses", o.fps));
    const double got = arv_camera_get_frame_rate(camera, nullptr);
    if (std::abs(got - o.fps) > 0.01 * o.fps)
      throw CameraError(fmt_rate("refuses", o.fps) + " (it runs at " + fmt_num(got) + " fps)");
    rate = got;
    asked_rate = o.fps;

    // Exposure and gain fixed, automatic control off (thesis 4.2.2).
    if (arv_camera_is_exposure_auto_available(camera, nullptr)) {
      arv_camera_set_exposure_time_auto(camera, ARV_AUTO_OFF, &e);
      check(e, "cannot switch automatic exposure off");
    }
    if (arv_camera_is_exposure_time_available(camera, nullptr)) {
      double emin = 0, emax = 0;
      arv_camera_get_exposure_time_bounds(camera, &emin, &emax, &e);
      check(e, "cannot read its exposure range");
      double exposure = o.exposure_us;
      if (exposure <= 0) {
        // Half the shortest period the camera will run at: fixed whatever the region.
        exposure = std::clamp(0.5e6 / std::max(o.fps, o.roi_fps), emin, emax);
      } else if (exposure < emin || exposure > emax) {
        throw CameraError("refuses exposure " + fmt_num(exposure) + " us (its range is " + fmt_num(emin) +
                          " to " + fmt_num(emax) + " us)");
      }
      arv_camera_set_exposure_time(camera, exposure, &e);
      check(e, "refuses exposure " + fmt_num(exposure) + " us");
    }
    if (arv_camera_is_gain_auto_available(camera, nullptr)) {
      arv_camera_set_gain_auto(camera, ARV_AUTO_OFF, &e);
      check(e, "cannot switch automatic gain off");
    }
    if (arv_camera_is_gain_available(camera, nullptr)) {
      double gmin = 0, gmax = 0;
      arv_camera_get_gain_bounds(camera, &gmin, &gmax, &e);
      check(e, "cannot read its gain range");
      if (o.gain < gmin || o.gain > gmax)
        throw CameraError("refuses gain " + fmt_num(o.gain) + " (its range is " + fmt_num(gmin) + " to " +
                          fmt_num(gmax) + ")");
      arv_camera_set_gain(camera, o.gain, &e);
      check(e, "refuses gain " + fmt_num(o.gain));
    }

    if (o.trigger == TriggerMode::kSoftware) {
      if (!arv_camera_is_software_trigger_supported(camera, nullptr))
        throw CameraError("has no software trigger");
      arv_camera_set_trigger(camera, "Software", &e);
      check(e, "refuses the software trigger");
    } else {
      arv_camera_clear_triggers(camera, &e);
      g_clear_error(&e);  // a camera without trigger features is free-running anyway
    }
    arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, &e);
    check(e, "refuses continuous acquisition");

    // Buffers sized for the full frame (the region since the frame rate was set above), so a change of
    // region never needs new ones.
    const cv::Rect r = roi.empty() ? cv::Rect({0, 0}, full) : roi;
    offset_increment = {std::max(1, arv_camera_get_x_offset_increment(camera, nullptr)),
                        std::max(1, arv_camera_get_y_offset_increment(camera, nullptr))};
    size_increment = {std::max(1, arv_camera_get_width_increment(camera, nullptr)),
                      std::max(1, arv_camera_get_height_increment(camera, nullptr))};
    const size_t payload =
        std::max<size_t>(arv_camera_get_payload(camera, nullptr),
                         static_cast<size_t>(full.width) * static_cast<size_t>(full.height));
    set_region(r);

    // GigE Vision: no packet socket. Aravis's packet socket (used when the process may open one, as
    // root) reads a TPACKET_V3 ring whose 2 MB blocks reach the stream thread only when full or after
    // their 5 ms retire timeout: at 320x240 that held every frame back by 4-5 ms (camera -> arrival p50
    // 4.2 ms at 100 fps, 5.7 ms at 200 fps, measured with the fake cameras). The plain UDP socket
    // hands each packet over as it comes.
    if (arv_camera_is_gv_device(camera))
      arv_camera_gv_set_stream_options(camera, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    stream_priority.store(o.realtime_priority);
    stream = o.realtime_priority > 0 ? arv_camera_create_stream(camera, on_stream_event, &stream_priority, &e)
                                     : arv_camera_create_stream(camera, nullptr, nullptr, &e);
    if (stream == nullptr) {
      std::string m = e != nullptr ? e->message : "unknown error";
      g_clear_error(&e);
      throw CameraError("cannot open its stream: " + m);
    }
    lending = std::make_shared<Lending>();
    lending->stream = stream;
    if (ARV_IS_GV_STREAM(stream))
      g_object_set(stream, "packet-resend",
                   o.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                   nullptr);
    for (int i = 0; i < std::max(2, o.buffers); ++i)
      arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));

    control_lost.store(false);
    lost_handler = g_signal_connect(arv_camera_get_device(camera), "control-lost",
                                    G_CALLBACK(on_control_lost), &control_lost);
    arv_camera_start_acquisition(camera, &e);
    check(e, "refuses to start acquisition");
    last_buffer_ns = steady_ns();
    skip_frames = 1;
  }

  // Sets the region (widened to the camera's increments) and remembers what the camera took.
  void set_region(const cv::Rect& wanted) {
    GError* e = nullptr;
    const int ix = offset_increment.width, iy = offset_increment.height;
    const int iw = size_increment.width, ih = size_increment.height;
    int x = wanted.x / ix * ix, y = wanted.y / iy * iy;
    int w = (wanted.br().x - x + iw - 1) / iw * iw, h = (wanted.br().y - y + ih - 1) / ih * ih;
    w = std::min(w, full.width - x);
    h = std::min(h, full.height - y);
    arv_camera_set_region(camera, x, y, w, h, &e);
    check(e, "refuses the region " + std::to_string(w) + "x" + std::to_string(h) + "+" + std::to_string(x) +
                 "+" + std::to_string(y));
    gint gx = 0, gy = 0, gw = 0, gh = 0;
    arv_camera_get_region(camera, &gx, &gy, &gw, &gh, nullptr);
    roi = cv::Rect(gx, gy, gw, gh);
  }

  // Where its present region would move to hold `wanted` with the same width and height: offsets
  // rounded down to its increments, the size what set_region would take for `wanted` (whose rounding
  // depends on the offsets' phase: up to one offset and one size step wider). nullopt: another size is
  // needed, or it takes no moves while streaming.
  std::optional<cv::Point> move_target(const cv::Rect& wanted) const {
    if (!moves_while_streaming || roi.empty() || wanted.empty()) return std::nullopt;
    const int x = wanted.x / offset_increment.width * offset_increment.width;
    const int y = wanted.y / offset_increment.height * offset_increment.height;
    const auto same_size = [](int have, int want, int offset_step, int size_step) {
      return have >= want && have <= want + offset_step - 1 + size_step - 1;
    };
    if (!same_size(roi.width, wanted.width, offset_increment.width, size_increment.width) ||
        !same_size(roi.height, wanted.height, offset_increment.height, size_increment.height))
      return std::nullopt;
    if (x + roi.width < wanted.br().x || y + roi.height < wanted.br().y || x + roi.width > full.width ||
        y + roi.height > full.height)
      return std::nullopt;
    return cv::Point(x, y);
  }

  // Checks that the offsets a move to `to` changes can be written now, while it streams.
  void check_move(cv::Point to) const {
    for (const auto& [feature, changes] :
         {std::pair{"OffsetX", to.x != roi.x}, std::pair{"OffsetY", to.y != roi.y}}) {
      if (!changes) continue;
      const std::string why = why_not_writable(camera, feature);
      if (!why.empty()) throw MoveRefused(why);
    }
  }

  // Writes one offset while it streams (the frames it fills from then on carry it).
  void write_offset(const char* feature, int value) {
    GError* e = nullptr;
    arv_camera_set_integer(camera, feature, value, &e);
    if (e != nullptr) {
      std::string m =
          std::string(feature) + " " + std::to_string(value) + " refused while streaming: " + e->message;
      g_clear_error(&e);
      throw MoveRefused(m);
    }
  }

  // After write_offset: reads the offsets back; the region is then the present one at `to`.
  void finish_move(cv::Point to) {
    GError* e = nullptr;
    const gint64 x = arv_camera_get_integer(camera, "OffsetX", &e);
    const gint64 y = e == nullptr ? arv_camera_get_integer(camera, "OffsetY", &e) : 0;
    if (e != nullptr) {
      std::string m = std::string("cannot read its offsets back after a move: ") + e->message;
      g_clear_error(&e);
      throw MoveRefused(m);
    }
    if (x != to.x || y != to.y)
      throw MoveRefused("kept offsets " + std::to_string(x) + "," + std::to_string(y) + " when moved to " +
                        std::to_string(to.x) + "," + std::to_string(to.y) + " while streaming");
    roi = cv::Rect(to, roi.size());
  }

  // The highest frame rate it accepts with its present region.
  double rate_upper_bound() const {
    GError* e = nullptr;
    double lo = 0, hi = 0;
    arv_camera_get_frame_rate_bounds(camera, &lo, &hi, &e);
    check(e, "cannot read its frame rate range");
    return hi;
  }

  // Sets the frame rate (acquisition stopped) and remembers what it took.
  void set_rate(double fps) {
    GError* e = nullptr;
    arv_camera_set_frame_rate(camera, fps, &e);
    check(e, fmt_rate("refuses", fps));
    asked_rate = fps;
    rate = arv_camera_get_frame_rate(camera, &e);
    check(e, "cannot read its frame rate back");
  }

  // Closes the stream (freeing its buffers) and the camera. `alive`: also stop acquisition first (a
  // dead camera would only make that wait for its timeouts).
  // (A camera that may be dead is handed to the reaper, in that order: stream, then camera.)
  void close(bool alive) {
    if (camera != nullptr && lost_handler != 0) {
      g_signal_handler_disconnect(arv_camera_get_device(camera), lost_handler);
      lost_handler = 0;
    }
    if (camera != nullptr && alive && stream != nullptr) arv_camera_stop_acquisition(camera, nullptr);
    if (lending) {
      // Buffers still lent to the graph are freed when it lets them go, not pushed to a closed stream.
      std::lock_guard<std::mutex> lock(lending->mutex);
      lending->stream = nullptr;
    }
    lending.reset();
    ArvStream* s = std::exchange(stream, nullptr);
    ArvCamera* c = std::exchange(camera, nullptr);
    auto release = [s, c] {
      if (s != nullptr) g_object_unref(s);
      if (c != nullptr) g_object_unref(c);
    };
    if (!alive && reaper != nullptr)
      reaper->post(release);
    else
      release();
  }

  static std::string fmt_num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }
  static std::string fmt_rate(const char* verb, double fps) {
    return std::string(verb) + " " + fmt_num(fps) + " fps";
  }
};

AravisSource::AravisSource(const CameraSpec& spec, const CaptureOptions& options)
    : spec_(spec), options_(options), pairer_(0, static_cast<size_t>(std::max(2, options.buffers / 2))) {
  if (options_.fps <= 0) throw io::InputError("camera input: the frame rate must be positive");
  if (!(options_.roi_fps >= 0))
    throw RegionRateError("camera input: the region frame rate must be 0 (off) or positive, not " +
                          Camera::fmt_num(options_.roi_fps));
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
    cams_[i] = std::make_unique<Camera>();
    cams_[i]->reaper = reaper_.get();
    cams_[i]->name = names[i];
    cams_[i]->stats = &stats_.cameras[static_cast<size_t>(i)];
    cams_[i]->stats->name = names[i];
  }
  for (int i = 0; i < n_cameras(); ++i) {
    Camera& c = *cams_[i];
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
  CaptureStats::RateSetting start;
  start.asked = options_.fps;
  for (int i = 0; i < n_cameras(); ++i) start.taken[static_cast<size_t>(i)] = cams_[i]->rate;
  start.times_set = 1;
  stats_.rates.push_back(start);
  settings_.push_back({roi(Side::kLeft), n_cameras() == 2 ? roi(Side::kRight) : cv::Rect(), 0});
}

AravisSource::~AravisSource() {
  dropped_.clear();
  for (int i = 0; i < n_cameras(); ++i) pairer_.clear(static_cast<Side>(i), DropReason::kUnpaired, dropped_);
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
  return stats_.rates[rate_index_].asked;
}

std::string AravisSource::describe() const {
  return spec_.layout == CameraSpec::Layout::kPair ? "aravis:" + spec_.left + "," + spec_.right
                                                   : "aravis-sbs:" + spec_.left;
}

CaptureStats AravisSource::stats() const {
  CaptureStats s = stats_;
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
  const Camera& c = *cams_[static_cast<int>(side)];
  return c.roi.empty() ? cv::Rect({0, 0}, c.full) : c.roi;
}

void AravisSource::count_drop(DropReason reason, int64_t n) {
  stats_.dropped[static_cast<size_t>(reason)] += n;
}

void AravisSource::give_back(const std::vector<DroppedFrame>& dropped) {
  for (const auto& d : dropped) {
    count_drop(d.reason);
    auto* buffer = reinterpret_cast<ArvBuffer*>(d.frame.handle);  // NOLINT(performance-no-int-to-ptr)
    Camera& c = *cams_[static_cast<int>(d.side)];
    if (c.stream != nullptr)
      arv_stream_push_buffer(c.stream, buffer);
    else
      g_object_unref(buffer);
  }
  dropped_.clear();
}

void AravisSource::take_buffer(Camera& cam, Side side, void* raw, int64_t now_ns) {
  auto* buffer = static_cast<ArvBuffer*>(raw);
  cam.last_buffer_ns = now_ns;
  cam.stats->received++;
  const ArvBufferStatus status = arv_buffer_get_status(buffer);
  // The first buffer after a (re)start is never returned, whatever its status (so two triggered
  // cameras skip the same trigger's answer); a bad one is counted as incomplete below.
  if (cam.skip_frames > 0) {
    cam.skip_frames--;
    if (status == ARV_BUFFER_STATUS_SUCCESS) {
      count_drop(DropReason::kStartup);
      arv_stream_push_buffer(cam.stream, buffer);
      return;
    }
  }
  if (status != ARV_BUFFER_STATUS_SUCCESS) {
    cam.stats->incomplete++;
    cam.stats->incomplete_by_status[status_name(status)]++;
    count_drop(DropReason::kIncomplete);
    arv_stream_push_buffer(cam.stream, buffer);
    return;
  }
  if (arv_buffer_get_payload_type(buffer) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE ||
      arv_buffer_get_image_pixel_format(buffer) != ARV_PIXEL_FORMAT_MONO_8) {
    count_drop(DropReason::kBadFormat);
    arv_stream_push_buffer(cam.stream, buffer);
    return;
  }
  if (spec_.layout == CameraSpec::Layout::kSideBySide) {
    if (newest_sbs_ != nullptr) {  // a newer frame is here: the waiting one is stale
      count_drop(DropReason::kStale);
      arv_stream_push_buffer(cam.stream, static_cast<ArvBuffer*>(newest_sbs_));
    }
    newest_sbs_ = buffer;
    return;
  }
  const Camera& other = *cams_[1 - static_cast<int>(side)];
  if (!other.connected()) {
    count_drop(DropReason::kPartnerLost);
    arv_stream_push_buffer(cam.stream, buffer);
    return;
  }
  int64_t ts = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
  if (ts == 0) ts = static_cast<int64_t>(arv_buffer_get_system_timestamp(buffer));
  pairer_.push(side, {ts, reinterpret_cast<uintptr_t>(buffer)}, dropped_);
  give_back(dropped_);
}

void AravisSource::drain(Camera& cam, Side side, int64_t now_ns) {
  while (cam.stream != nullptr) {
    ArvBuffer* b = arv_stream_try_pop_buffer(cam.stream);
    if (b == nullptr) break;
    take_buffer(cam, side, b, now_ns);
  }
}

void AravisSource::mark_lost(Side side, const std::string& why) {
  Camera& c = *cams_[static_cast<int>(side)];
  pairer_.clear(side, DropReason::kUnpaired, dropped_);
  if (n_cameras() == 2)
    pairer_.clear(static_cast<Side>(1 - static_cast<int>(side)), DropReason::kPartnerLost, dropped_);
  give_back(dropped_);
  if (newest_sbs_ != nullptr) {
    count_drop(DropReason::kUnpaired);
    arv_stream_push_buffer(c.stream, static_cast<ArvBuffer*>(newest_sbs_));
    newest_sbs_ = nullptr;
  }
  c.close(false);
  c.stats->connected = false;
  c.stats->disconnects++;
  c.stats->last_error = why;
  c.last_attempt_ns = steady_ns();
  trigger_outstanding_ = false;
}

void AravisSource::service_connections(int64_t now_ns) {
  const int64_t lost_after = int64_t{options_.lost_after_ms} * 1'000'000;
  const int64_t retry_every = int64_t{options_.reconnect_every_ms} * 1'000'000;
  for (int i = 0; i < n_cameras(); ++i) {
    Camera& c = *cams_[i];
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
          cam = Camera::open_by_name(name, open_id, address);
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
    Camera& c = *cams_[i];
    if (!c.connected() || (n_cameras() == 2 && pairer_.pending(static_cast<Side>(i)) > 0)) continue;
    ArvBuffer* b = arv_stream_timeout_pop_buffer(c.stream, static_cast<guint64>(slice_us));
    if (b != nullptr) take_buffer(c, static_cast<Side>(i), b, steady_ns());
    return;
  }
  std::this_thread::sleep_for(std::chrono::microseconds(std::max<int64_t>(slice_us, 100)));
}

namespace {

// A Mono8 buffer's image as Aravis describes it: its region of the sensor, its pixels and their stride.
struct BufferImage {
  gint x = 0, y = 0, w = 0, h = 0;
  gint x_padding = 0;
  const uint8_t* data = nullptr;
  size_t size = 0;
  size_t stride = 0;
  // The pixels the region needs are all there.
  bool complete() const {
    return data != nullptr && w > 0 && h > 0 &&
           size >= stride * static_cast<size_t>(h - 1) + static_cast<size_t>(w);
  }
};

BufferImage image_of(ArvBuffer* buffer) {
  BufferImage im;
  arv_buffer_get_image_region(buffer, &im.x, &im.y, &im.w, &im.h);
  gint y_padding = 0;
  arv_buffer_get_image_padding(buffer, &im.x_padding, &y_padding);
  im.data = static_cast<const uint8_t*>(arv_buffer_get_image_data(buffer, &im.size));
  im.stride = static_cast<size_t>(im.w) + static_cast<size_t>(std::max(0, im.x_padding));
  return im;
}

// Copies a Mono8 buffer's image into `out` (full-frame size). `half` < 0: the buffer holds a region of
// one camera's frame, copied to its place, pixels outside it set to 0. `half` 0 or 1: the buffer is a
// whole side-by-side frame and its left or right half is copied. Returns false if the buffer does not
// fit; `region` is what `out` holds.
bool copy_region(const BufferImage& im, cv::Mat& out, cv::Size full, int half, cv::Rect& region) {
  const gint x = im.x, y = im.y, w = im.w, h = im.h;
  const uint8_t* data = im.data;
  const size_t stride = im.stride;
  if (!im.complete()) return false;
  size_t src_x = 0;
  if (half >= 0) {
    if (x != 0 || y != 0 || w != 2 * full.width || h != full.height) return false;
    region = cv::Rect(0, 0, full.width, full.height);
    src_x = static_cast<size_t>(half) * static_cast<size_t>(full.width);
  } else {
    region = cv::Rect(x, y, w, h);
    if ((region & cv::Rect({0, 0}, full)) != region) return false;
  }
  if (out.type() != CV_8UC1 || out.size() != full) out.create(full, CV_8UC1);
  if (region.size() != full) out.setTo(0);
  for (int row = 0; row < region.height; ++row)
    std::memcpy(out.ptr<uint8_t>(region.y + row) + region.x, data + stride * static_cast<size_t>(row) + src_x,
                static_cast<size_t>(region.width));
  return true;
}

}  // namespace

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
    pi.left_camera_frame = arv_buffer_get_frame_id(lb);
    pi.right_camera_frame = arv_buffer_get_frame_id(rb);
    pi.ready_steady_ns = steady_ns();
    last_pair_ = pi;
    stats_.paired++;
    const cv::Rect full({0, 0}, frame_size_);
    if (pi.left_roi != full || pi.right_roi != full) stats_.windowed_pairs++;
    count_pair_rate(pi);
  } else {
    count_drop(DropReason::kBadFormat, 2);
  }
  if (!lent_left) arv_stream_push_buffer(cams_[0]->stream, lb);
  if (!lent_right) arv_stream_push_buffer(cams_[1]->stream, rb);
  if (ok) {
    stats_.lent += (lent_left ? 1 : 0) + (lent_right ? 1 : 0);
    stats_.copied += (lent_left ? 0 : 1) + (lent_right ? 0 : 1);
  }
  return ok;
}

bool AravisSource::take_pixels(void* raw, Camera& c, cv::Mat& out, cv::Rect& region, bool& lent) {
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
    pi.left_camera_frame = pi.right_camera_frame = arv_buffer_get_frame_id(b);
    pi.ready_steady_ns = steady_ns();
    last_pair_ = pi;
    stats_.paired++;
    stats_.copied += 2;  // the halves of one buffer: copied out (a strided view would pin it twice)
    stats_.rates[rate_index_].pairs++;  // one camera, no regions: its rate never changes
  } else {
    count_drop(DropReason::kBadFormat);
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
    Camera& c = *cams_[i];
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
      Camera& c = *cams_[i];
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
    Camera& c = *cams_[i];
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
  Camera& c = *cams_[camera];
  c.moves_while_streaming = false;
  if (options_.log)
    options_.log("capture: camera '" + c.name + "' takes no region move while it streams (" + why +
                 "): its regions change with acquisition stopped and restarted from now on");
}

void AravisSource::note_setting() {
  settings_.push_back({roi(Side::kLeft), roi(Side::kRight), rate_index_});
  while (settings_.size() > 16) settings_.pop_front();
}

void AravisSource::set_rate(bool (&stopped)[2]) {
  if (options_.roi_fps <= 0) return;  // the full-frame rate throughout
  const cv::Rect full({0, 0}, frame_size_);
  const bool windowed = roi(Side::kLeft) != full || roi(Side::kRight) != full;
  double asked = options_.fps;
  double bound[2] = {0, 0};
  if (windowed) {
    asked = options_.roi_fps;
    for (int i = 0; i < 2; ++i) {
      Camera& c = *cams_[i];
      if (!c.connected()) continue;
      try {
        bound[i] = c.rate_upper_bound();  // read after its region was set
        asked = std::min(asked, bound[i]);
      } catch (const CameraError& e) {
        stopped[i] = false;
        mark_lost(static_cast<Side>(i), e.what());
      }
    }
  }
  bool set_any = false;
  for (int i = 0; i < 2; ++i) {
    Camera& c = *cams_[i];
    if (!c.connected() || c.asked_rate == asked) continue;
    try {
      if (!stopped[i]) {
        GError* e = nullptr;
        arv_camera_stop_acquisition(c.camera, &e);
        check(e, "cannot stop acquisition to change the frame rate");
        stopped[i] = true;
      }
      c.set_rate(asked);
      set_any = true;
    } catch (const CameraError& e) {
      stopped[i] = false;
      mark_lost(static_cast<Side>(i), e.what());
    }
  }
  if (!set_any) return;

  // One entry per rate asked; the last values each camera took.
  auto& rates = stats_.rates;
  size_t index = 0;
  while (index < rates.size() && rates[index].asked != asked) ++index;
  if (index == rates.size()) rates.push_back({asked, {}, 0, 0});
  auto& entry = rates[index];
  for (int i = 0; i < 2; ++i)
    if (cams_[i]->connected()) entry.taken[static_cast<size_t>(i)] = cams_[i]->rate;
  entry.times_set++;
  if (index != rate_index_) stats_.rate_changes++;
  rate_index_ = index;
  if (options_.max_skew_ns <= 0) pairer_.set_max_skew(static_cast<int64_t>(0.5e9 / asked));

  if (options_.log) {
    std::string why = windowed ? "region rate " + Camera::fmt_num(options_.roi_fps) + " fps" : "full frame";
    if (windowed)
      why += ", upper bounds at the new regions " + Camera::fmt_num(bound[0]) + " / " +
             Camera::fmt_num(bound[1]) + " fps";
    options_.log("capture: frame rate " + Camera::fmt_num(asked) + " fps asked (" + why + "), cameras took " +
                 Camera::fmt_num(cams_[0]->rate) + " / " + Camera::fmt_num(cams_[1]->rate) + " fps");
  }
}

void AravisSource::restart(bool (&stopped)[2]) {
  for (int i = 0; i < 2; ++i) {
    Camera& c = *cams_[i];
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

void AravisSource::count_pair_rate(const CapturedPairInfo& pi) {
  // Each half's newest setting with its region. A move changes the regions (one camera's, or both a
  // frame apart) without changing the rate, so the halves of a pair read across a move may match two
  // settings, and a frame filled between a camera's OffsetX and OffsetY writes carries a region of no
  // setting: such a half takes the newest setting whose region has its size (moves keep the sizes).
  // The pair counts at the rate when both halves' settings have the same one.
  const auto find = [this](const cv::Rect& region, cv::Rect Setting::*side) -> const Setting* {
    const Setting* same_size = nullptr;
    for (auto it = settings_.rbegin(); it != settings_.rend(); ++it) {
      if ((*it).*side == region) return &*it;
      if (same_size == nullptr && ((*it).*side).size() == region.size()) same_size = &*it;
    }
    return same_size;
  };
  const Setting* left = find(pi.left_roi, &Setting::left);
  const Setting* right = find(pi.right_roi, &Setting::right);
  if (left != nullptr && right != nullptr && left->rate == right->rate)
    stats_.rates[left->rate].pairs++;
  else
    stats_.rate_unknown++;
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
