// The live view's server and tap (engine/view) over real sockets: every endpoint, the image stream, a
// client that goes away mid-stream, many clients at once, paths outside the page, and the tap's rules (at
// most one frame per display period, the last frame always, the newest frame wins).
#include <gtest/gtest.h>

#include <httplib.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "engine/flow/bodies.hpp"
#include "engine/view/live_view.hpp"
#include "engine/view/server.hpp"
#include "http_client.hpp"

namespace headtrack {
namespace {

using engine::view::LiveView;
using engine::view::SceneInfo;
using engine::view::ViewOptions;

SceneInfo scene() {
  SceneInfo s;
  s.source = "test";
  s.image = {160, 120};
  s.face = {20, 24};
  s.focal_px = 200;
  s.cx = 79.5;
  s.cy = 59.5;
  s.baseline_mm = 300;
  s.min_depth_mm = 600;
  s.max_depth_mm = 4000;
  s.recognition_threshold = 9;
  s.detection_threshold = 10;
  return s;
}

ViewOptions options(double display_fps) {
  ViewOptions o;
  o.address.port = 0;  // any free port on 127.0.0.1
  o.display_fps = display_fps;
  // Nice 19, not SCHED_IDLE: these tests check the tap's rules, and at SCHED_IDLE on a busy machine
  // (ctest -j2) they wait for an idle core (EncodesOnAnIdlePriorityThread checks the default).
  o.idle_priority = false;
  return o;
}

// A frame as the output stage has it: level-0 images (a gradient with the frame number in it), a pose
// with its face window, the latency stamps.
struct Frames {
  engine::flow::FrameWork w;
  explicit Frames(cv::Size size) {
    w.left.level[0].create(size, CV_8U);
    w.right.level[0].create(size, CV_8U);
  }
  engine::flow::FrameWork& frame(int64_t id) {
    for (int y = 0; y < w.left.level[0].rows; ++y)
      for (int x = 0; x < w.left.level[0].cols; ++x) {
        w.left.level[0].at<uchar>(y, x) = static_cast<uchar>((x + 2 * y + id) % 200 + 20);
        w.right.level[0].at<uchar>(y, x) = static_cast<uchar>(255 - (x + 2 * y + id) % 200 - 20);
      }
    w.info.frame_id = id;
    w.info.left_timestamp_ns = id * 10'000'000;
    w.record.clear();
    w.record.frame_id = id;
    const int64_t t = engine::steady_now_ns();
    w.record.arrival_ns = t;
    for (engine::Stage s : engine::kStages) {
      w.record.stamp_start(s, t);
      w.record.stamp_end(s, t + 1000);
    }
    w.record.output_ns = t + 5000;
    w.pose = {};
    w.pose.frame_id = id;
    w.pose.mode = Mode::kTrack;
    w.pose.side = Side::kLeft;
    w.pose.located = w.pose.valid = true;
    w.pose.centre = {40.0 + static_cast<double>(id % 50), 60};
    w.pose.window = {20, 24};
    w.pose.disparity = 12;
    w.pose.confidence = 4.5;
    w.pose.level = 1;
    w.pose.smoothed_mm = w.pose.raw_mm = {10, -20, 1500};
    return w;
  }
};

std::string get(int port, const std::string& path, int* status = nullptr) {
  test::HttpSocket s(port);
  EXPECT_TRUE(s.connected());
  EXPECT_TRUE(s.get(path));
  s.read_all();
  if (status != nullptr) *status = s.status();
  return s.body();
}

// The body of a chunked answer, as far as it is complete.
std::string dechunk(const std::string& body) {
  std::string out;
  size_t p = 0;
  while (true) {
    const auto eol = body.find("\r\n", p);
    if (eol == std::string::npos) break;
    const size_t n = std::stoul(body.substr(p, eol - p), nullptr, 16);
    if (n == 0 || eol + 2 + n + 2 > body.size()) break;
    out += body.substr(eol + 2, n);
    p = eol + 2 + n + 2;
  }
  return out;
}

// The JPEG parts of an MJPEG stream's (dechunked) body that are complete.
std::vector<cv::Mat> parts(const std::string& stream) {
  std::vector<cv::Mat> images;
  size_t p = 0;
  while (true) {
    const auto b = stream.find("--frame\r\n", p);
    if (b == std::string::npos) break;
    const auto len = stream.find("Content-Length: ", b);
    const auto head_end = stream.find("\r\n\r\n", b);
    if (len == std::string::npos || head_end == std::string::npos) break;
    const size_t n = std::stoul(stream.substr(len + 16, head_end - len - 16));
    if (head_end + 4 + n > stream.size()) break;
    const std::vector<uchar> bytes(stream.begin() + static_cast<std::ptrdiff_t>(head_end + 4),
                                   stream.begin() + static_cast<std::ptrdiff_t>(head_end + 4 + n));
    images.push_back(cv::imdecode(bytes, cv::IMREAD_GRAYSCALE));
    p = head_end + 4 + n;
  }
  return images;
}

double mean_abs_diff(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size()) return 1e9;
  cv::Mat d;
  cv::absdiff(a, b, d);
  return cv::mean(d)[0];
}

TEST(ViewAddress, ParsesHostAndPortAndRefusesTheRest) {
  auto a = engine::view::parse_address("9000");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 9000);
  a = engine::view::parse_address("0.0.0.0:8080");
  EXPECT_EQ(a.host, "0.0.0.0");
  EXPECT_EQ(a.port, 8080);
  for (const char* bad : {"", "x", ":80", "127.0.0.1:", "127.0.0.1:65536", "1.2.3.4:-1", "80a"})
    EXPECT_THROW(engine::view::parse_address(bad), std::invalid_argument) << bad;
}

TEST(ViewServer, RefusesAnAddressInUse) {
  LiveView a(options(30), scene());
  ViewOptions o = options(30);
  o.address.port = a.port();
  EXPECT_THROW(LiveView(o, scene()), std::runtime_error);
}

TEST(ViewServer, ServesThePageInfoStateAndImages) {
  LiveView view(options(1000), scene());
  int status = 0;
  const std::string page = get(view.port(), "/", &status);
  EXPECT_EQ(status, 200);
  EXPECT_NE(page.find("<canvas id=\"left\""), std::string::npos);
  EXPECT_EQ(page.find("http://"), std::string::npos) << "the page loads nothing from elsewhere";
  EXPECT_EQ(page.find("https://"), std::string::npos);
  const std::string info = get(view.port(), "/api/info", &status);
  EXPECT_EQ(status, 200);
  EXPECT_NE(info.find("\"image\":[160,120]"), std::string::npos) << info;
  EXPECT_NE(info.find("\"thresholds\":{\"recognition\":9,\"detection\":10}"), std::string::npos) << info;
  // Before the first frame: no state, no image.
  get(view.port(), "/api/state", &status);
  EXPECT_EQ(status, 404);
  get(view.port(), "/api/left.jpg", &status);
  EXPECT_EQ(status, 404);
  get(view.port(), "/api/left.bmp", &status);
  EXPECT_EQ(status, 404);

  Frames f(scene().image);
  view.on_frame(f.frame(7), false);
  view.flush();
  const std::string state = get(view.port(), "/api/state", &status);
  EXPECT_EQ(status, 200);
  EXPECT_NE(state.find("\"frame\":7,"), std::string::npos) << state;
  EXPECT_NE(state.find("\"mode\":\"track\""), std::string::npos) << state;
  EXPECT_NE(state.find("\"side\":\"left\""), std::string::npos) << state;
  EXPECT_NE(state.find("\"face_box\":[37,48,20,24]"), std::string::npos) << state;     // centre 47,60
  EXPECT_NE(state.find("\"partner_box\":[25,48,20,24]"), std::string::npos) << state;  // - disparity 12
  EXPECT_NE(state.find("\"position\":[10,-20,1500]"), std::string::npos) << state;
  EXPECT_NE(state.find("{\"name\":\"tracker\",\"p50_us\":1.0,\"p99_us\":1.0}"), std::string::npos) << state;
  EXPECT_NE(state.find("\"end_to_end\":{\"p50_us\":5.0"), std::string::npos) << state;
  EXPECT_NE(state.find("\"finished\":false"), std::string::npos) << state;
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::string jpeg =
        get(view.port(), side == Side::kLeft ? "/api/left.jpg" : "/api/right.jpg", &status);
    EXPECT_EQ(status, 200);
    const cv::Mat img = cv::imdecode(std::vector<uchar>(jpeg.begin(), jpeg.end()), cv::IMREAD_GRAYSCALE);
    const cv::Mat& want = side == Side::kLeft ? f.w.left.level[0] : f.w.right.level[0];
    EXPECT_LT(mean_abs_diff(img, want), 3.0) << "the image served is the frame's (JPEG)";
    // The BMP (what the page loads over loopback) is the frame itself, pixel for pixel.
    const std::string bmp =
        get(view.port(), side == Side::kLeft ? "/api/left.bmp" : "/api/right.bmp", &status);
    EXPECT_EQ(status, 200);
    ASSERT_GT(bmp.size(), 2U);
    EXPECT_EQ(bmp.substr(0, 2), "BM");
    const cv::Mat exact = cv::imdecode(std::vector<uchar>(bmp.begin(), bmp.end()), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(exact.type(), CV_8UC1) << "an 8-bit grey BMP";
    ASSERT_EQ(exact.size(), want.size());
    EXPECT_EQ(cv::norm(exact, want, cv::NORM_INF), 0) << "the image served is the frame's (BMP)";
  }
  view.on_end();
  EXPECT_NE(get(view.port(), "/api/state").find("\"finished\":true"), std::string::npos);
}

TEST(ViewServer, RefusesPathsOutsideThePage) {
  LiveView view(options(30), scene());
  for (const char* path : {"/../../etc/passwd", "/etc/passwd", "/index.html", "/api/", "/api/left.png",
                           "/stream/left.jpg", "/%2e%2e/%2e%2e/etc/passwd", "/api/../../etc/passwd"}) {
    int status = 0;
    const std::string body = get(view.port(), path, &status);
    EXPECT_EQ(status, 404) << path;
    EXPECT_EQ(body.find("root:"), std::string::npos) << path;
  }
  int status = 0;
  get(view.port(), "/api/state?frame=abc", &status);
  EXPECT_EQ(status, 400);
}

TEST(ViewTap, TakesAtMostOneFramePerDisplayPeriodAndTheLastAlways) {
  // A display period far longer than the test: only the first frame is due, then the input's last.
  LiveView view(options(1e-6), scene());
  Frames f(scene().image);
  for (int64_t i = 0; i < 200; ++i) view.on_frame(f.frame(i), false);
  view.flush();
  EXPECT_EQ(view.counts().offered, 200);
  EXPECT_EQ(view.counts().taken, 1);
  EXPECT_NE(get(view.port(), "/api/state").find("\"frame\":0,"), std::string::npos);
  view.on_frame(f.frame(200), true);
  view.flush();
  EXPECT_EQ(view.counts().taken, 2);
  const std::string state = get(view.port(), "/api/state");
  EXPECT_NE(state.find("\"frame\":200,"), std::string::npos) << state;
  // The counts cover every frame, not only those shown.
  EXPECT_NE(state.find("\"counts\":{\"frames\":201,\"located\":201,\"tracking\":201"), std::string::npos)
      << state;
}

TEST(ViewTap, SaysTheRunEndedOnlyWithItsLastFrame) {
  // The run ends (on_end) right after its last frame, before the encoder (lowest priority, a large
  // image, encoded at its own size) has published it: the state then still shows the earlier frame, and
  // must not say the run ended; once the last frame is published, its state says so. (CI once saw
  // "finished" with frame 22 of 40.)
  ViewOptions o = options(1e-6);
  o.max_image_width = 2400;
  LiveView view(o, scene());
  Frames f(cv::Size(2400, 1800));
  view.on_frame(f.frame(1), false);
  view.flush();
  view.on_frame(f.frame(99), true);
  view.on_end();
  const std::optional<std::string> early = view.state_json(-1);
  ASSERT_TRUE(early.has_value());
  if (early->find("\"finished\":true") != std::string::npos) {
    EXPECT_NE(early->find("\"frame\":99,"), std::string::npos) << *early;
  }
  view.flush();
  const std::string state = get(view.port(), "/api/state");
  EXPECT_NE(state.find("\"frame\":99,"), std::string::npos) << state;
  EXPECT_NE(state.find("\"finished\":true"), std::string::npos) << state;
}

TEST(ViewTap, TheNewestFrameWinsAndNothingQueues) {
  // Every frame due: the tap takes each one, the encoder publishes what it gets to (the others are
  // overwritten in the middle slot), and what is published last is the newest frame.
  LiveView view(options(1e9), scene());
  Frames f(scene().image);
  for (int64_t i = 0; i < 500; ++i) view.on_frame(f.frame(i), false);
  view.flush();
  const auto c = view.counts();
  EXPECT_EQ(c.taken, 500);
  EXPECT_LE(c.published, c.taken);
  EXPECT_GE(c.published, 1);
  EXPECT_NE(get(view.port(), "/api/state").find("\"frame\":499,"), std::string::npos);
}

TEST(ViewTap, ServesAFrameWiderThanThePageReducedAndDrawsItAtTheFramesSize) {
  // 640x480 with the default max_image_width (320): the page gets a 320x240 JPEG, the 2x2 average of
  // the frame, while the info and the windows stay in the frame's pixels.
  SceneInfo big = scene();
  big.image = {640, 480};
  LiveView view(options(1e9), big);
  Frames f(big.image);
  view.on_frame(f.frame(3), false);
  view.flush();
  EXPECT_NE(get(view.port(), "/api/info").find("\"image\":[640,480]"), std::string::npos);
  EXPECT_NE(get(view.port(), "/api/state").find("\"face_box\":[33,48,20,24]"), std::string::npos)
      << get(view.port(), "/api/state");
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const std::string jpeg = get(view.port(), side == Side::kLeft ? "/api/left.jpg" : "/api/right.jpg");
    const cv::Mat img = cv::imdecode(std::vector<uchar>(jpeg.begin(), jpeg.end()), cv::IMREAD_GRAYSCALE);
    ASSERT_EQ(img.size(), cv::Size(320, 240)) << to_string(side);
    cv::Mat want;
    cv::resize(side == Side::kLeft ? f.w.left.level[0] : f.w.right.level[0], want, img.size(), 0, 0,
               cv::INTER_AREA);
    EXPECT_LT(mean_abs_diff(img, want), 3.0) << "the reduced image is the frame's (JPEG)";
    const std::string bmp = get(view.port(), side == Side::kLeft ? "/api/left.bmp" : "/api/right.bmp");
    const cv::Mat exact = cv::imdecode(std::vector<uchar>(bmp.begin(), bmp.end()), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(exact.size(), cv::Size(320, 240)) << to_string(side);
    EXPECT_EQ(cv::norm(exact, want, cv::NORM_INF), 0) << "the reduced image is the frame's (BMP)";
  }
  // At its own size when allowed.
  ViewOptions o = options(1e9);
  o.max_image_width = 640;
  LiveView full(o, big);
  full.on_frame(f.frame(4), false);
  full.flush();
  const std::string jpeg = get(full.port(), "/api/left.jpg");
  EXPECT_EQ(cv::imdecode(std::vector<uchar>(jpeg.begin(), jpeg.end()), cv::IMREAD_GRAYSCALE).size(),
            big.image);
}

TEST(ViewTap, EncodesOnAnIdlePriorityThread) {
  // The encoder ("headtrack-view") runs at SCHED_IDLE (no privilege needed to lower oneself to it): a
  // tracker thread that wakes takes its core at once. Where the system refuses it, nice 19.
  ViewOptions o = options(30);
  o.idle_priority = ViewOptions{}.idle_priority;
  ASSERT_TRUE(o.idle_priority) << "the view's default is SCHED_IDLE";
  LiveView view(o, scene());
  // The thread names itself after lowering its priority, when it starts: once named, its policy is set.
  std::vector<pid_t> named;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (named.empty() && std::chrono::steady_clock::now() < deadline) {
    for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
      std::ifstream comm(task.path() / "comm");
      std::string name;
      std::getline(comm, name);
      if (name == "headtrack-view") named.push_back(static_cast<pid_t>(std::stol(task.path().filename())));
    }
    if (named.empty()) std::this_thread::yield();
  }
  ASSERT_EQ(named.size(), 1U) << "no (or several) headtrack-view threads: the encoder names itself";
  EXPECT_EQ(sched_getscheduler(named[0]), SCHED_IDLE) << "the view's encoder is not at SCHED_IDLE";
  // Any thread lowers itself so, no privilege needed.
  int policy = -1;
  bool idle = false;
  std::thread([&] {
    idle = engine::view::lower_this_thread_priority();
    policy = sched_getscheduler(0);
  }).join();
  EXPECT_TRUE(idle);
  EXPECT_EQ(policy, SCHED_IDLE);
}

TEST(ViewTap, CountsDropsAtTheHeadByReason) {
  LiveView view(options(1e9), scene());
  view.on_drop(engine::DropReason::no_token);
  view.on_drop(engine::DropReason::no_token);
  view.on_drop(engine::DropReason::pool_empty);
  Frames f(scene().image);
  view.on_frame(f.frame(0), false);
  view.flush();
  EXPECT_NE(get(view.port(), "/api/state")
                .find("\"dropped\":3,\"dropped_by_reason\":{\"pool_empty\":1,\"no_token\":2,"
                      "\"capture_error\":0}"),
            std::string::npos)
      << get(view.port(), "/api/state");
}

TEST(ViewStream, SendsEachNewFrameAsAJpegPart) {
  LiveView view(options(1e9), scene());
  Frames f(scene().image);
  view.on_frame(f.frame(0), false);
  view.flush();
  test::HttpSocket s(view.port());
  ASSERT_TRUE(s.get("/stream/left.mjpg"));
  const auto head_end = s.read_until("\r\n\r\n");
  ASSERT_TRUE(head_end);
  EXPECT_EQ(s.status(), 200);
  EXPECT_NE(s.data.find("multipart/x-mixed-replace; boundary=frame"), std::string::npos) << s.data;
  // Frames 1, 2, ... until the stream has brought three whole parts; the last of them is a newer frame.
  std::vector<cv::Mat> got;
  for (int64_t i = 1; got.size() < 3 && i < 10000; ++i) {
    view.on_frame(f.frame(i), false);
    view.flush();
    // Each new frame gives one more part; read as far as it goes.
    s.read_until("--frame", s.data.size());
    got = parts(dechunk(s.body()));
  }
  ASSERT_GE(got.size(), 3U);
  for (const auto& img : got) EXPECT_EQ(img.size(), scene().image);
}

TEST(ViewStream, AClientThatLeavesMidStreamFreesItsStreamAndOthersGoOn) {
  LiveView view(options(1e9), scene());
  Frames f(scene().image);
  view.on_frame(f.frame(0), false);
  view.flush();
  {
    // Kept open: every stream the server allows, then one more, refused with 503.
    std::vector<std::unique_ptr<test::HttpSocket>> open;
    for (int i = 0; i < engine::view::Server::kMaxStreams; ++i) {
      open.push_back(std::make_unique<test::HttpSocket>(view.port()));
      ASSERT_TRUE(open.back()->get("/stream/right.mjpg"));
      ASSERT_TRUE(open.back()->read_until("--frame")) << "stream " << i;
    }
    test::HttpSocket extra(view.port());
    ASSERT_TRUE(extra.get("/stream/right.mjpg"));
    extra.read_all();
    EXPECT_EQ(extra.status(), 503);
    // One leaves in the middle of a part: it read the part's head only, then closes.
    open.front()->close();
    // The others go on getting frames while the server notices the closed one at its next write.
    for (int64_t i = 1; i <= 3; ++i) {
      view.on_frame(f.frame(i), false);
      view.flush();
    }
    for (size_t k = 1; k < open.size(); ++k) EXPECT_TRUE(open[k]->read_until("--frame", 20)) << k;
  }
  // Every stream closed: the server frees their threads and slots when it next writes to them; a new
  // client is then served a stream again (the frames that make the server write come from this loop).
  bool served = false;
  for (int64_t i = 4; i < 2000 && !served; ++i) {
    view.on_frame(f.frame(i), false);
    view.flush();
    test::HttpSocket s(view.port());
    if (!s.get("/stream/left.mjpg")) continue;
    if (!s.read_until("\r\n\r\n")) continue;
    if (s.status() == 200) {
      view.on_frame(f.frame(++i), false);
      view.flush();
      served = s.read_until("Content-Type: image/jpeg").has_value();
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the server has not written yet
    }
  }
  EXPECT_TRUE(served);
  int status = 0;
  get(view.port(), "/api/state", &status);
  EXPECT_EQ(status, 200);
}

TEST(ViewServer, ManyClientsAtOnce) {
  LiveView view(options(1e9), scene());
  Frames f(scene().image);
  view.on_frame(f.frame(3), false);
  view.flush();
  constexpr int kClients = 40;
  std::atomic<int> ok{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i)
    clients.emplace_back([&, i] {
      httplib::Client c("127.0.0.1", view.port());
      c.set_read_timeout(30, 0);
      const auto state = c.Get("/api/state");
      const auto image = c.Get(i % 2 ? "/api/left.jpg" : "/api/right.jpg");
      const auto page = c.Get("/");
      if (state && state->status == 200 && state->body.find("\"frame\":3,") != std::string::npos && image &&
          image->status == 200 && image->body.size() > 100 && page && page->status == 200)
        ok.fetch_add(1);
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(ok.load(), kClients);
}

}  // namespace
}  // namespace headtrack
