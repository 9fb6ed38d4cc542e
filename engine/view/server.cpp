#include "engine/view/server.hpp"

#include <fmt/format.h>
#include <httplib.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <sys/socket.h>

#include <charconv>
#include <chrono>
#include <stdexcept>

#include "engine/view/page.hpp"

namespace headtrack::engine::view {

bool lower_this_thread_priority(bool idle) noexcept {
  // On Linux a thread's policy and nice value are its own (the thread id). Nice 19 first: it is what
  // the thread keeps where SCHED_IDLE is refused (a seccomp filter, a kernel without it).
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 19);
  // SCHED_IDLE needs no privilege (any thread may lower itself to it). A nice-19 thread still takes a
  // share of a busy core in full slices (on 6.x kernels a woken tracker thread may wait up to one slice,
  // about 1-3 ms, behind it); a SCHED_IDLE one is preempted at once by any normal thread that wakes.
  if (!idle) return false;
  const sched_param param{};
  return ::sched_setscheduler(::gettid(), SCHED_IDLE, &param) == 0;
}

Address parse_address(const std::string& text) {
  Address a;
  std::string port = text;
  if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    a.host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (a.host.empty()) throw std::invalid_argument("'" + text + "': the host before ':' is empty");
  }
  int p = -1;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
  if (port.empty() || ec != std::errc() || end != port.data() + port.size() || p < 0 || p > 65535)
    throw std::invalid_argument("'" + text + "': the port must be a number from 0 to 65535 ([HOST:]PORT)");
  a.port = p;
  return a;
}

std::string_view Backend::page() {
  return page_html();
}
std::optional<std::string> Backend::probe_wait(int64_t, std::chrono::milliseconds) {
  return std::nullopt;
}
bool Backend::probe_shown(int64_t) {
  return false;
}

namespace {

int64_t frame_param(const httplib::Request& req, const char* name = "frame") {
  if (!req.has_param(name)) return -1;
  const std::string v = req.get_param_value(name);
  int64_t f = -1;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), f);
  if (ec != std::errc() || end != v.data() + v.size() || f < 0) return -2;  // refused below
  return f;
}

void no_cache(httplib::Response& res) {
  res.set_header("Cache-Control", "no-store");
}

}  // namespace

Server::Server(const Address& address, Backend& backend)
    : address_(address), backend_(backend), http_(std::make_unique<httplib::Server>()) {
  // Enough threads for a page's requests and the streams' (each open stream holds one).
  http_->new_task_queue = [] { return new httplib::ThreadPool(kMaxStreams + 8); };
  http_->set_keep_alive_timeout(2);
  http_->set_read_timeout(5);
  http_->set_write_timeout(5);
  // httplib's default socket options add SO_REUSEPORT, with which a second server on the same port
  // binds as well and the kernel shares the connections between the two: SO_REUSEADDR only, so a port
  // in use is refused.
  http_->set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  routes();
  if (address_.port == 0) {
    port_ = http_->bind_to_any_port(address_.host);
  } else {
    port_ = http_->bind_to_port(address_.host, address_.port) ? address_.port : -1;
  }
  if (port_ <= 0)
    throw std::runtime_error(
        fmt::format("--view {}:{}: cannot listen there (address in use, or not this "
                    "machine's?)",
                    address_.host, address_.port));
  thread_ = std::thread([this] {
    lower_this_thread_priority(false);
    http_->listen_after_bind();
    listen_returned_.store(true);
  });
  // stop() does nothing before the server runs: wait for it, so the destructor always ends it.
  while (!http_->is_running() && !listen_returned_.load())
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

Server::~Server() {
  stopping_.store(true);
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string Server::url() const {
  return fmt::format("http://{}:{}/", address_.host, port_);
}

void Server::routes() {
  // Nice 19, not SCHED_IDLE: a request costs little, and a page (or the latency probe's page, whose
  // handler stamps when a flip was drawn) served at SCHED_IDLE by a machine whose cores are busy, the
  // browser's included, waits for an idle core (test_live_train's screenshot timed out so at load 12).
  http_->set_pre_routing_handler([](const httplib::Request&, httplib::Response&) {
    thread_local bool lowered = false;
    if (!lowered) {
      lower_this_thread_priority(false);
      lowered = true;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  http_->Get("/", [this](const httplib::Request&, httplib::Response& res) {
    no_cache(res);
    res.set_content(std::string(backend_.page()), "text/html; charset=utf-8");
  });
  http_->Get("/api/probe", [this](const httplib::Request& req, httplib::Response& res) {
    no_cache(res);
    const int64_t after = frame_param(req, "after");
    if (after < -1) {
      res.status = 400;
      res.set_content("after must be a flip number\n", "text/plain");
      return;
    }
    auto s = backend_.probe_wait(after, std::chrono::milliseconds(stopping_.load() ? 0 : 1000));
    if (!s) {
      res.status = 404;
      res.set_content("no latency probe here\n", "text/plain");
      return;
    }
    res.set_content(*s, "application/json");
  });
  http_->Post("/api/probe/shown", [this](const httplib::Request& req, httplib::Response& res) {
    no_cache(res);
    const int64_t flip = frame_param(req, "flip");
    if (flip < 0) {
      res.status = 400;
      res.set_content("flip must be a flip number\n", "text/plain");
      return;
    }
    if (!backend_.probe_shown(flip)) {
      res.status = 404;
      res.set_content("no latency probe here\n", "text/plain");
      return;
    }
    res.status = 204;
  });
  http_->Get("/api/info", [this](const httplib::Request&, httplib::Response& res) {
    no_cache(res);
    res.set_content(backend_.info_json(), "application/json");
  });
  http_->Get("/api/state", [this](const httplib::Request& req, httplib::Response& res) {
    no_cache(res);
    const int64_t f = frame_param(req);
    if (f < -1) {
      res.status = 400;
      res.set_content("frame must be a frame number\n", "text/plain");
      return;
    }
    auto s = backend_.state_json(f);
    if (!s) {
      res.status = 404;
      res.set_content(f < 0 ? "no frame yet\n" : "no such frame\n", "text/plain");
      return;
    }
    res.set_content(*s, "application/json");
  });
  http_->Get(R"(/api/(left|right)\.(bmp|jpg))", [this](const httplib::Request& req, httplib::Response& res) {
    no_cache(res);
    const Side side = req.matches[1] == "left" ? Side::kLeft : Side::kRight;
    const ImageFormat format = req.matches[2] == "bmp" ? ImageFormat::kBmp : ImageFormat::kJpeg;
    const int64_t f = frame_param(req);
    auto bytes = f < -1 ? nullptr : backend_.image(side, f, format);
    if (!bytes) {
      res.status = f < -1 ? 400 : 404;
      res.set_content("no such image\n", "text/plain");
      return;
    }
    res.set_content(*bytes, format == ImageFormat::kBmp ? "image/bmp" : "image/jpeg");
  });
  http_->Get(R"(/stream/(left|right)\.mjpg)", [this](const httplib::Request& req, httplib::Response& res) {
    const Side side = req.matches[1] == "left" ? Side::kLeft : Side::kRight;
    if (!backend_.wait_newer(-1, std::chrono::milliseconds(0))) {
      res.status = 404;
      res.set_content("no live stream here (a recording: /api/left.jpg?frame=N)\n", "text/plain");
      return;
    }
    if (streams_.fetch_add(1) >= kMaxStreams) {
      streams_.fetch_sub(1);
      res.status = 503;
      res.set_content(fmt::format("{} image streams are open already\n", kMaxStreams), "text/plain");
      return;
    }
    no_cache(res);
    res.set_chunked_content_provider(
        "multipart/x-mixed-replace; boundary=frame",
        [this, side, last = int64_t{-1}](size_t, httplib::DataSink& sink) mutable {
          // One part per new frame; the wait wakes every 200 ms to see whether the server stops.
          while (!stopping_.load()) {
            const auto seq = backend_.wait_newer(last, std::chrono::milliseconds(200));
            if (!seq || *seq == last) continue;
            last = *seq;
            auto jpeg = backend_.image(side, -1, ImageFormat::kJpeg);
            if (!jpeg) continue;
            const std::string head = fmt::format(
                "--frame\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\r\n", jpeg->size());
            // A client that went away fails the write: the stream ends and its thread is free again.
            if (!sink.write(head.data(), head.size()) || !sink.write(jpeg->data(), jpeg->size()) ||
                !sink.write("\r\n", 2))
              return false;
            return true;
          }
          sink.done();
          return true;
        },
        [this](bool) { streams_.fetch_sub(1); });
  });
}

}  // namespace headtrack::engine::view
