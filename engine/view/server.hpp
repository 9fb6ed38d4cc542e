// The view's HTTP server (cpp-httplib, Debian's libcpp-httplib-dev): the page (page.hpp, embedded in
// the binary), the state as JSON and the camera images as JPEG, from a backend that is either the
// live tap (live_view.hpp) or a recording (recording_view.hpp). Nothing is read from disk by path, so
// a request outside the page's few paths is refused (404).
//
//   GET /                       the page (HTML, its script and style inline)
//   GET /api/info               what does not change: the mode (live/review), image size, rig, thresholds
//   GET /api/state[?frame=N]    one frame's state (live: the newest; review: frame N)
//   GET /api/left.bmp[?frame=N] that frame's image (live: N is the state's "seq", the newest if gone),
//   GET /api/right.bmp[?frame=N] uncompressed: what the page loads when it is opened over loopback
//   GET /api/left.jpg[?frame=N] the same as JPEG: what the page loads from another machine (encoded on
//   GET /api/right.jpg[?frame=N] the server's thread when asked)
//   GET /stream/left.mjpg       live: the images as they come, multipart/x-mixed-replace (MJPEG)
//   GET /stream/right.mjpg
//   GET /api/probe[?after=N]    the latency probe's square (probe_square.hpp): its flip and colour, once
//                               it is past flip N (a long poll of up to 1 s); 404 from other backends
//   POST /api/probe/shown?flip=N  the probe's page drew flip N
//
// The server's threads (its accepting thread and its pool) run at nice 19, so the page never takes a
// core from the tracker; the live view's encoder, which does the view's real work while nobody watches
// from another machine, at SCHED_IDLE.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>

#include "base/vocabulary.hpp"

namespace httplib {
class Server;
}

namespace headtrack::engine::view {

// Where the page is served: `--view [HOST:]PORT`.
struct Address {
  std::string host = "127.0.0.1";  // loopback unless a host is given
  int port = 8080;                 // 0: any free port (tests)
};
// "8080", "127.0.0.1:8080", "0.0.0.0:8080", "localhost:0"; std::invalid_argument saying what is wrong.
Address parse_address(const std::string& text);

// How the server sends a camera image: BMP (8-bit with a grey palette, uncompressed: about 9 us at
// 320x240 against 165 us for the JPEG, so the live view's encoder takes almost nothing from a busy
// core; 77 KB a frame, what the page asks for over loopback) or JPEG (what it asks for from another
// machine, and the MJPEG stream's parts).
enum class ImageFormat : uint8_t { kBmp, kJpeg };

class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string info_json() = 0;
  // A frame's state (frame < 0: the newest); empty when there is none (yet, or out of range).
  virtual std::optional<std::string> state_json(int64_t frame) = 0;
  // A frame's camera image as BMP or JPEG bytes (frame < 0: the newest); null when there is none.
  virtual std::shared_ptr<const std::string> image(Side side, int64_t frame, ImageFormat format) = 0;
  // Live: waits up to `timeout` for a frame newer than `after` and returns the newest's number (or
  // `after` when none came); a backend without a live stream returns nullopt (streams are refused).
  virtual std::optional<int64_t> wait_newer(int64_t after, std::chrono::milliseconds timeout) = 0;
  // The page at "/" (default: the view's page, page.hpp).
  virtual std::string_view page();
  // The latency probe's square (probe_square.hpp): waits up to `timeout` for a flip after `after` and
  // returns the square's state as JSON; nullopt from a backend that is not a probe (404).
  virtual std::optional<std::string> probe_wait(int64_t after, std::chrono::milliseconds timeout);
  // The probe's page drew flip `flip`; false from a backend that is not a probe (404).
  virtual bool probe_shown(int64_t flip);
};

class Server {
 public:
  // Listens on `address` at once (port 0: a free port, see port()); throws std::runtime_error naming
  // the address when it cannot. `backend` outlives the server.
  Server(const Address& address, Backend& backend);
  ~Server();  // stops: open streams end, the threads are joined
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const { return port_; }
  std::string url() const;  // http://HOST:PORT/

  static constexpr int kMaxStreams = 16;  // open image streams at once; more are answered 503

 private:
  void routes();

  Address address_;
  Backend& backend_;
  std::unique_ptr<httplib::Server> http_;
  std::atomic<bool> stopping_{false};
  std::atomic<int> streams_{0};
  std::atomic<bool> listen_returned_{false};
  int port_ = 0;
  std::thread thread_;
};

// This thread at the lowest priority: the live view's encoder. SCHED_IDLE (it runs only
// when no normal thread wants its core, and yields at once to one that wakes); true when it got it,
// false when the system refused it (or `idle` is false) and the thread runs at nice 19 instead.
bool lower_this_thread_priority(bool idle = true) noexcept;

}  // namespace headtrack::engine::view
