#include "capture/aravis/fake_cameras.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "base/realtime.hpp"

namespace headtrack::capture {

void load_frame_loops(io::FrameSource& source, int64_t max_frames, FrameLoop& left, FrameLoop& right) {
  auto l = std::make_shared<std::vector<cv::Mat>>();
  auto r = std::make_shared<std::vector<cv::Mat>>();
  cv::Mat a, b;
  io::FrameInfo info;
  while (static_cast<int64_t>(l->size()) < max_frames && source.read(a, b, info)) {
    if (a.type() != CV_8UC1 || b.type() != CV_8UC1 || a.size() != b.size())
      throw io::InputError(source.describe() + ": frame " + std::to_string(l->size()) +
                           " is not a pair of 8-bit gray images of one size");
    l->push_back(a.clone());
    r->push_back(b.clone());
  }
  if (l->empty()) throw io::InputError(source.describe() + ": no frames to serve");
  left = std::move(l);
  right = std::move(r);
}

namespace {

// One frame of a recording served at `fps`.
uint64_t recording_period_ns(double fps) {
  return static_cast<uint64_t>(std::llround(1e9 / fps));
}

constexpr guint32 kMono8 = ARV_PIXEL_FORMAT_MONO_8;
constexpr guint32 kMono16 = ARV_PIXEL_FORMAT_MONO_16;

// The fake camera's own GenICam description, changed as `o` asks, written to a temporary file:
// without its Mono8 entry, with a readout limit (AcquisitionFramePeriod's minimum max(1000 us, Height x
// line time) instead of a fixed 1000 us), and/or with OffsetX/OffsetY locked while it acquires.
std::string write_genicam(const FakeCameraOptions& o, const std::string& serial) {
  ArvFakeCamera* probe = arv_fake_camera_new("PROBE");
  size_t size = 0;
  const char* xml = arv_fake_camera_get_genicam_xml(probe, &size);
  std::string text(xml, size);
  g_object_unref(probe);
  if (o.without_mono8) {
    const auto begin = text.find("<EnumEntry Name=\"Mono8\"");
    const auto end = begin == std::string::npos ? std::string::npos : text.find("</EnumEntry>", begin);
    if (end == std::string::npos)
      throw io::InputError("the fake camera's GenICam description has no Mono8 entry to remove");
    text.erase(begin, end + std::strlen("</EnumEntry>") - begin);
  }
  if (o.line_time_us > 0) {
    const std::string fixed_min = "<Min>1000</Min>";
    const auto node = text.find("<Integer Name=\"AcquisitionFramePeriod\"");
    const auto node_end = node == std::string::npos ? std::string::npos : text.find("</Integer>", node);
    const auto min = node == std::string::npos ? std::string::npos : text.find(fixed_min, node);
    const auto root_end = text.rfind("</RegisterDescription>");
    if (node_end == std::string::npos || min == std::string::npos || min > node_end ||
        root_end == std::string::npos)
      throw io::InputError(
          "the fake camera's GenICam description has no AcquisitionFramePeriod minimum of 1000 us to "
          "replace");
    text.replace(min, fixed_min.size(), "<pMin>HeadtrackFramePeriodMin</pMin>");
    const std::string t = std::to_string(o.line_time_us);
    text.insert(text.rfind("</RegisterDescription>"),
                "<IntSwissKnife Name=\"HeadtrackFramePeriodMin\" NameSpace=\"Custom\">"
                "<pVariable Name=\"H\">Height</pVariable><Formula>((H * " +
                    t + ") &gt; 1000) ? (H * " + t + ") : 1000</Formula></IntSwissKnife>\n");
  }
  if (o.offsets_locked_while_streaming) {
    for (const std::string name : {"OffsetX", "OffsetY"}) {
      const std::string open = "<Integer Name=\"" + name + "\" NameSpace=\"Standard\">";
      const auto node = text.find(open);
      if (node == std::string::npos)
        throw io::InputError("the fake camera's GenICam description has no " + name + " to lock");
      text.insert(node + open.size(), "<pIsLocked>HeadtrackAcquiring</pIsLocked>");
    }
    // The acquisition flag the fake camera keeps (ARV_FAKE_CAMERA_REGISTER_ACQUISITION): 1 while it acquires.
    char address[32];
    std::snprintf(address, sizeof address, "0x%x", unsigned{ARV_FAKE_CAMERA_REGISTER_ACQUISITION});
    text.insert(text.rfind("</RegisterDescription>"),
                std::string("<IntReg Name=\"HeadtrackAcquiring\" NameSpace=\"Custom\"><Address>") + address +
                    "</Address><Length>4</Length><AccessMode>RO</AccessMode><pPort>Device</pPort>"
                    "<Sign>Unsigned</Sign><Endianess>BigEndian</Endianess></IntReg>\n");
  }
  const auto path = std::filesystem::temp_directory_path() /
                    ("headtrack-fake-camera-" + serial + "-" + std::to_string(::getpid()) + ".xml");
  std::ofstream(path, std::ios::binary) << text;
  return path.string();
}

}  // namespace

struct FakeCamera::Impl {
  FrameLoop frames;
  std::string address;
  std::string serial;
  std::string genicam_file;  // our temporary file, if any
  ArvGvFakeCamera* gv = nullptr;
  ArvFakeCamera* fake = nullptr;
  std::atomic<int64_t> sent{0};
  uint64_t triggered = 0;  // frames sent in software-trigger mode (the fake camera's thread only)
  std::shared_ptr<TriggerMoments> moments;  // shared with the other cameras of this process, or null
  int realtime_priority = 0;
  bool priority_set = false;                       // the fake camera's thread only
  uint64_t recording_period_ns = 0;                // 1 / FakeCameraOptions::fps: one recording frame
  std::function<void(int64_t, cv::Mat&)> content;  // FakeCameraOptions::content
  cv::Mat drawn;                                   // what `content` drew (the fake camera's thread only)

  // Runs on the fake camera's thread for every frame it sends, before the packets go out.
  static void fill(ArvBuffer* buffer, void* data, guint32, guint32, ArvPixelFormat pixel_format) {
    auto* self = static_cast<Impl*>(data);
    if (!self->priority_set) {
      // The camera's thread paces the frames: raised once, on its first frame (it is Aravis's thread).
      self->priority_set = true;
      if (self->realtime_priority > 0 && !base::make_realtime(self->realtime_priority))
        std::fprintf(stderr, "fake camera %s: SCHED_FIFO priority %d refused (needs root)\n",
                     self->address.c_str(), self->realtime_priority);
    }
    const auto& loop = *self->frames;
    const size_t n = loop.size();
    size_t index = 0;
    if (arv_fake_camera_is_in_software_trigger_mode(self->fake)) {
      const auto filled = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));  // CLOCK_REALTIME ns
      TriggerMoments::Moment m{self->triggered++, filled};
      if (self->moments != nullptr) m = self->moments->take(self, filled);
      // One stamp per moment, a frame period apart at least (trigger_moments.hpp): sent no earlier.
      if (m.stamp_ns > filled) std::this_thread::sleep_for(std::chrono::nanoseconds(m.stamp_ns - filled));
      arv_buffer_set_timestamp(buffer, static_cast<guint64>(m.stamp_ns));
      index = static_cast<size_t>(m.index % n);
    } else {
      // The fake camera stamps a frame when it fills it, a little after its frame slot began (later
      // still on a busy machine). Stamp it with the start of its slot (of the period the client set)
      // instead, as a camera stamps the start of exposure: two cameras then give one slot one
      // timestamp and one frame index. The frame is the recording's at that moment of world time.
      guint32 period_us = 0;
      arv_fake_camera_read_register(self->fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                    &period_us);
      const uint64_t period_ns = uint64_t{std::max<guint32>(period_us, 1)} * 1000;
      const uint64_t start = arv_buffer_get_timestamp(buffer) / period_ns * period_ns;
      arv_buffer_set_timestamp(buffer, start);
      index = static_cast<size_t>((start / self->recording_period_ns) % n);
    }
    if (self->content) self->content(static_cast<int64_t>(arv_buffer_get_timestamp(buffer)), self->drawn);
    const cv::Mat& frame = self->content ? self->drawn : loop[index];
    const int x = arv_buffer_get_image_x(buffer), y = arv_buffer_get_image_y(buffer);
    const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
    // arv_buffer_get_data reports size 0 inside the callback (NOTES.md): the buffer holds w*h pixels.
    size_t size = 0;
    auto* out = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, &size)));
    if (out == nullptr || w <= 0 || h <= 0) return;
    const size_t bytes_per_pixel = pixel_format == kMono16 ? 2 : 1;
    std::memset(out, 0, static_cast<size_t>(w) * static_cast<size_t>(h) * bytes_per_pixel);
    if (pixel_format == kMono8) {
      // The region the client asked for; what lies outside the frames stays 0.
      const cv::Rect inside = cv::Rect(x, y, w, h) & cv::Rect({0, 0}, frame.size());
      for (int row = inside.y; row < inside.br().y; ++row)
        std::memcpy(out + static_cast<size_t>(row - y) * static_cast<size_t>(w) + (inside.x - x),
                    frame.ptr<uint8_t>(row) + inside.x, static_cast<size_t>(inside.width));
    }
    self->sent.fetch_add(1);
  }
};

std::shared_ptr<TriggerMoments> shared_trigger_moments(double fps) {
  if (!(fps > 0)) throw io::InputError("trigger moments: the recording's frame rate must be positive");
  return std::make_shared<TriggerMoments>(static_cast<int64_t>(recording_period_ns(fps)));
}

FakeCamera::FakeCamera(FrameLoop frames, const std::string& address, const std::string& serial,
                       const FakeCameraOptions& options)
    : impl_(std::make_unique<Impl>()) {
  in_addr a{};
  if (inet_pton(AF_INET, address.c_str(), &a) != 1)
    throw io::InputError("fake camera address '" + address + "' is not an IPv4 address");
  if (serial.empty() || serial.size() >= 16)
    throw io::InputError("fake camera serial '" + serial + "' must have 1 to 15 characters");
  if (!(options.fps > 0 && options.fps <= 1000))
    throw io::InputError("fake camera frame rate " + std::to_string(options.fps) +
                         " is outside 0 to 1000 fps");
  if (options.line_time_us < 0 || options.line_time_us > 10000)
    throw io::InputError("fake camera line time " + std::to_string(options.line_time_us) +
                         " us is outside 0 to 10000 us");
  if (!(options.lost_packet_ratio >= 0 && options.lost_packet_ratio <= 1))
    throw io::InputError("lost packet ratio " + std::to_string(options.lost_packet_ratio) +
                         " is outside 0 to 1");
  if (!frames || frames->empty()) throw io::InputError("fake camera " + address + ": no frames to serve");
  Impl& s = *impl_;
  s.frames = std::move(frames);
  s.address = address;
  s.serial = serial;
  s.realtime_priority = options.realtime_priority;
  s.recording_period_ns = recording_period_ns(options.fps);
  s.moments = options.trigger_moments;
  const cv::Size size = s.frames->front().size();
  s.content = options.content;
  if (s.content) s.drawn = cv::Mat(size, CV_8UC1, cv::Scalar(0));

  if (options.without_mono8 || options.line_time_us > 0 || options.offsets_locked_while_streaming)
    s.genicam_file = write_genicam(options, serial);
  s.gv = s.genicam_file.empty()
             ? arv_gv_fake_camera_new(address.c_str(), serial.c_str())
             : arv_gv_fake_camera_new_full(address.c_str(), serial.c_str(), s.genicam_file.c_str());
  if (s.gv == nullptr || !arv_gv_fake_camera_is_running(s.gv)) {
    if (s.gv != nullptr) g_object_unref(s.gv);
    if (!s.genicam_file.empty()) std::filesystem::remove(s.genicam_file);
    throw io::InputError(
        "cannot start a fake camera on " + address +
        " (the address must be on a local interface and not used by another camera; two cameras "
        "on one machine need two addresses: see scripts/netns)");
  }
  s.fake = arv_gv_fake_camera_get_fake_camera(s.gv);
  g_object_set(s.gv, "gvsp-lost-ratio", options.lost_packet_ratio, nullptr);

  // The sensor is the recording's size; start at full frame, at the requested rate.
  const auto w = static_cast<guint32>(size.width), h = static_cast<guint32>(size.height);
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, w);
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, h);
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, w);
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, h);
  arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                 static_cast<guint32>(std::lround(1e6 / options.fps)));
  if (options.without_mono8)
    arv_fake_camera_write_register(s.fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT, kMono16);
  // In trigger mode the fake camera looks for a trigger once per 1/frequency: answer within 1 ms.
  arv_fake_camera_set_trigger_frequency(s.fake, 1000.0);
  arv_fake_camera_set_fill_pattern(s.fake, &Impl::fill, &s);
}

FakeCamera::~FakeCamera() {
  // Stops the camera's thread (so the fill callback no longer runs) before the frames go.
  g_object_unref(impl_->gv);
  if (!impl_->genicam_file.empty()) {
    std::error_code ec;
    std::filesystem::remove(impl_->genicam_file, ec);
  }
}

const std::string& FakeCamera::address() const {
  return impl_->address;
}
const std::string& FakeCamera::serial() const {
  return impl_->serial;
}
cv::Size FakeCamera::size() const {
  return impl_->frames->front().size();
}
int64_t FakeCamera::frames_sent() const {
  return impl_->sent.load();
}

}  // namespace headtrack::capture
