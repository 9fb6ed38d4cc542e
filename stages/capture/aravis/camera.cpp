#include "capture/aravis/camera.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

#include "base/realtime.hpp"
#include "capture/aravis/aravis_util.hpp"
#include "capture/aravis/stream_guard.hpp"

namespace headtrack::capture {

namespace {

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

namespace {

in_addr_t ipv4_of(GSocketAddress* s) {
  GInetAddress* a = s != nullptr ? g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(s)) : nullptr;
  if (a == nullptr || g_inet_address_get_family(a) != G_SOCKET_FAMILY_IPV4) return 0;
  in_addr_t v = 0;
  std::memcpy(&v, g_inet_address_to_bytes(a), sizeof v);
  return v;
}

// A GigE Vision camera just opened: its control socket (the unconnected UDP socket on its interface's
// address that the open added) takes datagrams only from the camera's GVCP port (stream_guard.hpp).
void guard_control(ArvCamera* cam, const std::vector<UdpSocket>& before) {
  if (!arv_camera_is_gv_device(cam)) return;
  auto* device = ARV_GV_DEVICE(arv_camera_get_device(cam));
  const in_addr_t camera = ipv4_of(arv_gv_device_get_device_address(device));
  const in_addr_t local = ipv4_of(arv_gv_device_get_interface_address(device));
  if (camera == 0 || local == 0) throw CameraError("cannot guard its control channel: not an IPv4 camera");
  int guarded = 0;
  for (const UdpSocket& u : unconnected_udp_sockets()) {
    if (u.address != local) continue;
    const bool old = std::any_of(before.begin(), before.end(),
                                 [&](const UdpSocket& b) { return b.fd == u.fd && b.inode == u.inode; });
    if (old) continue;
    attach_control_guard(u.fd, camera);
    ++guarded;
  }
  if (guarded == 0) throw CameraError("cannot guard its control channel: no new socket of this process");
}

}  // namespace

ArvCamera* AravisCamera::open_by_name(const std::string& name, std::string& open_id, std::string& address) {
  GError* e = nullptr;
  open_id = resolve_camera(name, address);
  // One open (or stream creation) at a time makes sockets: those this open adds are the camera's.
  std::lock_guard<std::mutex> lock(control_socket_lock());
  const std::vector<UdpSocket> before = unconnected_udp_sockets();
  ArvCamera* cam = arv_camera_new(open_id.c_str(), &e);
  if (cam == nullptr) {
    std::string m = e != nullptr ? e->message : "unknown error";
    g_clear_error(&e);
    throw CameraError("cannot open" + (address.empty() ? "" : " " + address) + ": " + m);
  }
  try {
    guard_control(cam, before);
  } catch (...) {
    g_object_unref(cam);
    throw;
  }
  return cam;
}

void AravisCamera::open(const CaptureOptions& o) {
  adopt(open_by_name(name, open_id, stats->address), o);
}

void AravisCamera::adopt(ArvCamera* opened, const CaptureOptions& o) {
  camera = opened;
  try {
    configure(o);
  } catch (...) {
    close(false);
    throw;
  }
}

void AravisCamera::configure(const CaptureOptions& o) {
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
  if (!has_mono8) throw CameraError("refuses Mono8 (it offers " + (offered.empty() ? "none" : offered) + ")");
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
      throw RegionRateRefused("refuses the region frame rate " + fmt_num(o.roi_fps) + " fps (its range is " +
                              fmt_num(slo) + " to " + fmt_num(shi) + " fps even at its smallest region, " +
                              std::to_string(wmin) + "x" + std::to_string(hmin) + ")");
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
  increments.offset = {std::max(1, arv_camera_get_x_offset_increment(camera, nullptr)),
                       std::max(1, arv_camera_get_y_offset_increment(camera, nullptr))};
  increments.size = {std::max(1, arv_camera_get_width_increment(camera, nullptr)),
                     std::max(1, arv_camera_get_height_increment(camera, nullptr))};
  const size_t payload = std::max<size_t>(arv_camera_get_payload(camera, nullptr),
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
  std::unique_lock<std::mutex> sockets(control_socket_lock());  // its socket is not a control socket
  stream = o.realtime_priority > 0 ? arv_camera_create_stream(camera, on_stream_event, &stream_priority, &e)
                                   : arv_camera_create_stream(camera, nullptr, nullptr, &e);
  if (stream == nullptr) {
    std::string m = e != nullptr ? e->message : "unknown error";
    g_clear_error(&e);
    throw CameraError("cannot open its stream: " + m);
  }
  if (ARV_IS_GV_STREAM(stream)) guard_stream(payload);
  sockets.unlock();
  lending = std::make_shared<Lending>();
  lending->stream = stream;
  if (ARV_IS_GV_STREAM(stream))
    g_object_set(stream, "packet-resend",
                 o.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                 nullptr);
  for (int i = 0; i < std::max(2, o.buffers); ++i)
    arv_stream_push_buffer(stream, arv_buffer_new_allocate(payload));

  control_lost.store(false);
  lost_handler = g_signal_connect(arv_camera_get_device(camera), "control-lost", G_CALLBACK(on_control_lost),
                                  &control_lost);
  arv_camera_start_acquisition(camera, &e);
  check(e, "refuses to start acquisition");
  last_buffer_ns = steady_ns();
  skip_frames = 1;
}

void AravisCamera::guard_stream(size_t payload) {
  auto* device = ARV_GV_DEVICE(arv_camera_get_device(camera));
  StreamGuard g;
  g.camera_address = ipv4_of(arv_gv_device_get_device_address(device));
  const in_addr_t local = ipv4_of(arv_gv_device_get_interface_address(device));
  GError* e = nullptr;
  // The camera's stream source port, where it has the register (GigE Vision 2.0's SCSP; 0 if unknown).
  const gint64 source_port = arv_device_get_integer_feature_value(ARV_DEVICE(device), "ArvGevSCSP", &e);
  g_clear_error(&e);
  g.camera_port = source_port > 0 && source_port < 65536 ? static_cast<uint16_t>(source_port) : 0;
  const guint packet_size = arv_camera_gv_get_packet_size(camera, &e);
  g_clear_error(&e);
  g.max_packet_id = last_packet_id(payload, packet_size);
  const uint16_t port = arv_gv_stream_get_port(ARV_GV_STREAM(stream));
  if (g.camera_address == 0 || local == 0)
    throw CameraError("cannot guard its stream: not an IPv4 camera and interface");
  stream_fd = find_udp_socket(local, port);
  if (stream_fd < 0)
    throw CameraError("cannot guard its stream: no socket of this process is bound to its port " +
                      std::to_string(port));
  attach_stream_guard(stream_fd, g);
}

int64_t AravisCamera::refused_packets() const {
  return refused_before + socket_drops(stream_fd);
}

void AravisCamera::set_region(const cv::Rect& wanted) {
  GError* e = nullptr;
  const cv::Rect r = round_region(wanted, increments, full);
  arv_camera_set_region(camera, r.x, r.y, r.width, r.height, &e);
  check(e, "refuses the region " + std::to_string(r.width) + "x" + std::to_string(r.height) + "+" +
               std::to_string(r.x) + "+" + std::to_string(r.y));
  gint gx = 0, gy = 0, gw = 0, gh = 0;
  arv_camera_get_region(camera, &gx, &gy, &gw, &gh, nullptr);
  roi = cv::Rect(gx, gy, gw, gh);
}

std::optional<cv::Point> AravisCamera::move_target(const cv::Rect& wanted) const {
  if (!moves_while_streaming) return std::nullopt;
  return capture::move_target(roi, wanted, increments, full);
}

void AravisCamera::check_move(cv::Point to) const {
  for (const auto& [feature, changes] :
       {std::pair{"OffsetX", to.x != roi.x}, std::pair{"OffsetY", to.y != roi.y}}) {
    if (!changes) continue;
    const std::string why = why_not_writable(camera, feature);
    if (!why.empty()) throw MoveRefused(why);
  }
}

void AravisCamera::write_offset(const char* feature, int value) {
  GError* e = nullptr;
  arv_camera_set_integer(camera, feature, value, &e);
  if (e != nullptr) {
    std::string m =
        std::string(feature) + " " + std::to_string(value) + " refused while streaming: " + e->message;
    g_clear_error(&e);
    throw MoveRefused(m);
  }
}

void AravisCamera::finish_move(cv::Point to) {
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

double AravisCamera::rate_upper_bound() const {
  GError* e = nullptr;
  double lo = 0, hi = 0;
  arv_camera_get_frame_rate_bounds(camera, &lo, &hi, &e);
  check(e, "cannot read its frame rate range");
  return hi;
}

void AravisCamera::set_rate(double fps) {
  GError* e = nullptr;
  arv_camera_set_frame_rate(camera, fps, &e);
  check(e, fmt_rate("refuses", fps));
  asked_rate = fps;
  rate = arv_camera_get_frame_rate(camera, &e);
  check(e, "cannot read its frame rate back");
}

void AravisCamera::close(bool alive) {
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
  refused_before = refused_packets();  // the socket goes with the stream
  stream_fd = -1;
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

}  // namespace headtrack::capture
