// UDP output as its users receive it.
// 1. opentrack: a receiver that parses exactly as opentrack's UDP input (tracker-udp,
//    ftnoir_tracker_udp.cpp) does: each pending datagram read into one double[6] in host order, at most
//    48 bytes (a shorter datagram overwrites only its first bytes), the pose taken when none of the six
//    is NaN. Every pose it takes is the poses file's smoothed position in opentrack's convention (x, -y,
//    z in cm), and TY rises when the simulated head rises.
// 2. cmake --install into a temporary prefix; a downstream project (tests/install/downstream) built
//    with find_package(headtrack) and with pkg-config receives the packets of a run of the installed
//    program.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>
#include <thread>
#include <vector>

#include "eval/truth.hpp"
#include "headtrack/packet.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "track/pose_csv.hpp"

namespace headtrack {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

// opentrack's UDP input, on its own thread, parsing as tracker-udp does. `taken` records the pose after
// each datagram is read (the state opentrack's data() would hand on at that moment, NaN rule applied).
class OpentrackUdpInput {
 public:
  OpentrackUdpInput() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    const int buffer = 4 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { run(); });
  }
  ~OpentrackUdpInput() { stop(); }
  uint16_t port() const { return port_; }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  std::vector<std::array<double, 6>> taken;
  std::vector<ssize_t> sizes;

 private:
  void run() {
    static_assert(std::endian::native == std::endian::little, "opentrack reads host order; the packet is LE");
    double last_recv_pose[6] = {0, 0, 0, 0, 0, 0};
    double last_recv_pose2[6] = {0, 0, 0, 0, 0, 0};
    while (!stop_.load()) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 73) != 1) continue;  // sock.waitForReadyRead(73)
      bool ok = false;
      do {
        const ssize_t sz =
            ::recv(fd_, reinterpret_cast<char*>(last_recv_pose2), sizeof(double[6]), MSG_DONTWAIT);
        if (sz > 0) ok = true;
        if (sz < 0) break;
        sizes.push_back(sz);
        std::array<double, 6> now{};
        bool nan = false;
        for (int i = 0; i < 6; ++i) nan = nan || std::isnan(last_recv_pose2[i]);
        for (int i = 0; i < 6; ++i) now[i] = nan ? last_recv_pose[i] : last_recv_pose2[i];
        taken.push_back(now);
      } while (true);
      bool nan = false;
      for (int i = 0; i < 6; ++i) nan = nan || std::isnan(last_recv_pose2[i]);
      if (ok && !nan)
        for (int i = 0; i < 6; ++i) last_recv_pose[i] = last_recv_pose2[i];
    }
  }
  int fd_ = -1;
  uint16_t port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class Packets : public ::testing::Test {
 protected:
  // A user trained on a drawn face (no shared data needed), and a recording of that face moving up and
  // down (sweep-y).
  static void SetUpTestSuite() {
    dir_ = new test::TempDir();
    const fs::path root = dir_->path();
    cv::Mat face(120, 100, CV_8U);
    cv::RNG rng(11);
    rng.fill(face, cv::RNG::UNIFORM, 10, 40);
    cv::circle(face, {50, 60}, 30, cv::Scalar(200), cv::FILLED);
    cv::circle(face, {40, 50}, 5, cv::Scalar(60), cv::FILLED);
    cv::circle(face, {60, 50}, 5, cv::Scalar(60), cv::FILLED);
    cv::ellipse(face, {50, 75}, {10, 4}, 0, 0, 360, cv::Scalar(90), cv::FILLED);
    ASSERT_TRUE(cv::imwrite((root / "face.png").string(), face));
    const std::string target = " --target image:" + (root / "face.png").string() + "@0,0,100,120 --noise 1";
    const std::string bin = q(test::headtrack_binary());
    auto r = test::run_command(bin + " simulate --out " + q(root / "train") + target +
                               " --trajectory training --frames 512");
    ASSERT_EQ(r.status, 0) << r.output;
    r = test::run_command(bin + " simulate --out " + q(root / "test") + target +
                          " --trajectory sweep-y --frames 200 --seed 5");
    ASSERT_EQ(r.status, 0) << r.output;
    r = test::run_command(bin + " train --input " + q(root / "train") + " --user u --profiles " +
                          q(root / "profiles") + " --ellipse-left " +
                          sim::first_target_ellipse(root / "train"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string track_args() {
    return " track --input " + q(dir_->path() / "test") + " --user u --profiles " +
           q(dir_->path() / "profiles");
  }
  static test::TempDir* dir_;
};
test::TempDir* Packets::dir_ = nullptr;

TEST_F(Packets, OpentrackGetsItsOwnConventionYUp) {
  OpentrackUdpInput opentrack;
  const fs::path poses = dir_->path() / "opentrack-poses.csv";
  // The headtrack packets to a port nobody listens on (the opentrack socket's + 1 may be anyone's).
  const auto r = test::run_command(q(test::headtrack_binary()) + track_args() + " --poses " + q(poses) +
                                   " --udp 127.0.0.1:" + std::to_string(opentrack.port()) +
                                   " --udp-headtrack 127.0.0.1:9");
  ASSERT_EQ(r.status, 0) << r.output;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last datagrams (loopback: at once)
  opentrack.stop();

  std::vector<track::Pose> valid;
  for (const auto& p : track::read_pose_csv(poses))
    if (p.valid) valid.push_back(p);
  ASSERT_GT(valid.size(), 100u) << r.output;
  ASSERT_EQ(opentrack.taken.size(), valid.size()) << "one opentrack packet per frame with a 3D position";
  for (const ssize_t s : opentrack.sizes) EXPECT_EQ(s, 48);
  const eval::Truth truth = eval::read_truth_csv(dir_->path() / "test" / "truth.csv");
  std::vector<double> ty, truth_y;
  for (size_t i = 0; i < valid.size(); ++i) {
    const auto& o = opentrack.taken[i];
    const auto& p = valid[i];
    // The poses file holds 2 decimals of mm (0.001 cm covers them).
    EXPECT_NEAR(o[0], p.smoothed_mm.x / 10, 1e-3) << "frame " << p.frame_id;
    EXPECT_NEAR(o[1], -p.smoothed_mm.y / 10, 1e-3) << "frame " << p.frame_id << ": TY is -y (up)";
    EXPECT_NEAR(o[2], p.smoothed_mm.z / 10, 1e-3) << "frame " << p.frame_id;
    for (int k = 3; k < 6; ++k) EXPECT_EQ(o[k], 0.0);
    if (const auto* t = truth.target(p.frame_id)) {
      ty.push_back(o[1]);
      truth_y.push_back(t->position_mm.y);
    }
  }
  // The simulated head goes up (camera y falls) and down: TY follows it with the opposite sign of the
  // camera's y, i.e. up is positive, as opentrack's own camera trackers send it.
  ASSERT_GT(ty.size(), 50u);
  double mt = 0, my = 0;
  for (size_t i = 0; i < ty.size(); ++i) mt += ty[i], my += truth_y[i];
  mt /= static_cast<double>(ty.size());
  my /= static_cast<double>(ty.size());
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < ty.size(); ++i) {
    sxy += (ty[i] - mt) * (truth_y[i] - my);
    sxx += (ty[i] - mt) * (ty[i] - mt);
    syy += (truth_y[i] - my) * (truth_y[i] - my);
  }
  const double corr = sxy / std::sqrt(sxx * syy);
  EXPECT_LT(corr, -0.95) << "TY against the true camera y over " << ty.size() << " frames";
  const auto [lo, hi] = std::minmax_element(truth_y.begin(), truth_y.end());
  EXPECT_GT(*hi - *lo, 100.0) << "the head moved at least 10 cm up and down";
}

// Runs `command` in the background, its output (stdout and stderr) collected; the first line is waited for.
class Background {
 public:
  explicit Background(const std::string& command) {
    pipe_ = ::popen((command + " 2>&1").c_str(), "r");
    EXPECT_NE(pipe_, nullptr);
    char line[512];
    if (pipe_ != nullptr && std::fgets(line, sizeof line, pipe_) != nullptr) first_ = line;
    reader_ = std::thread([this] {
      char buf[4096];
      while (pipe_ != nullptr) {
        const size_t n = std::fread(buf, 1, sizeof buf, pipe_);
        if (n == 0) break;
        rest_.append(buf, n);
      }
    });
  }
  ~Background() { finish(); }
  const std::string& first_line() const { return first_; }
  // Waits for the end; returns its exit status.
  int finish() {
    if (reader_.joinable()) reader_.join();
    if (pipe_ != nullptr) {
      const int st = ::pclose(pipe_);
      pipe_ = nullptr;
      status_ = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    }
    return status_;
  }
  const std::string& output() const { return rest_; }

 private:
  FILE* pipe_ = nullptr;
  std::string first_, rest_;
  std::thread reader_;
  int status_ = -1;
};

TEST_F(Packets, AnInstalledTreeServesADownstreamProject) {
  const fs::path& root = dir_->path();
  const fs::path prefix = root / "prefix";
  const std::string build_dir = HEADTRACK_BINARY_DIR;
  auto r = test::run_command(std::string(HEADTRACK_CMAKE) + " --install " + q(build_dir) + " --prefix " +
                             q(prefix));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(fs::is_regular_file(prefix / "bin" / "headtrack"));
  ASSERT_TRUE(fs::is_regular_file(prefix / "include" / "headtrack" / "packet.hpp"));
  ASSERT_TRUE(fs::is_regular_file(prefix / "include" / "headtrack" / "receiver.hpp"));

  // With CMake: find_package(headtrack) through CMAKE_PREFIX_PATH, nothing of the build tree.
  const fs::path src = fs::path(HEADTRACK_SOURCE_DIR) / "tests" / "install" / "downstream";
  r = test::run_command(std::string(HEADTRACK_CMAKE) + " -S " + q(src) + " -B " + q(root / "ds-build") +
                        " -DCMAKE_PREFIX_PATH=" + q(prefix) + " -DCMAKE_BUILD_TYPE=Release");
  ASSERT_EQ(r.status, 0) << r.output;
  r = test::run_command(std::string(HEADTRACK_CMAKE) + " --build " + q(root / "ds-build"));
  ASSERT_EQ(r.status, 0) << r.output;
  // With pkg-config alone (the .pc file finds its prefix from where it lies).
  const auto libdir_pc = test::run_command("find " + q(prefix) + " -name headtrack.pc");
  ASSERT_EQ(libdir_pc.status, 0);
  const fs::path pc = fs::path(libdir_pc.output.substr(0, libdir_pc.output.find('\n')));
  ASSERT_TRUE(fs::is_regular_file(pc)) << libdir_pc.output;
  r = test::run_command(std::string(HEADTRACK_CXX) + " -std=c++17 " + q(src / "receive.cpp") + " -o " +
                        q(root / "receive-pc") + " $(PKG_CONFIG_PATH=" + q(pc.parent_path()) +
                        " pkg-config --cflags --libs headtrack)");
  ASSERT_EQ(r.status, 0) << r.output;

  // Both receive a run of the installed program (60 frames: one packet each).
  for (const fs::path& receiver : {root / "ds-build" / "receive", root / "receive-pc"}) {
    Background rx(q(receiver) + " 0 60");
    std::smatch m;
    const std::string first = rx.first_line();
    ASSERT_TRUE(std::regex_search(first, m, std::regex("listening on port (\\d+)"))) << first;
    const fs::path poses = root / (receiver.filename().string() + "-poses.csv");
    const auto t =
        test::run_command(q(prefix / "bin" / "headtrack") + track_args() + " --frames 60 --poses " +
                          q(poses) + " --udp 127.0.0.1:9 --udp-headtrack 127.0.0.1:" + m[1].str());
    ASSERT_EQ(t.status, 0) << t.output;
    ASSERT_EQ(rx.finish(), 0) << rx.output();
    // One line per frame, in order, with the poses file's position in the camera's frame (y down).
    std::map<int64_t, track::Pose> by_frame;
    for (const auto& p : track::read_pose_csv(poses)) by_frame[p.frame_id] = p;
    std::istringstream lines(rx.output());
    std::string line;
    int n = 0, with_position = 0;
    const std::regex row(R"(frame (\d+) (track|recognize) (?:x (\S+) y (\S+) z (\S+) mm|no position))");
    while (std::getline(lines, line)) {
      ASSERT_TRUE(std::regex_search(line, m, row)) << line;
      const int64_t frame = std::stoll(m[1].str());
      EXPECT_EQ(frame, n) << "packets in frame order";
      ASSERT_TRUE(by_frame.count(frame)) << line;
      const auto& p = by_frame[frame];
      EXPECT_EQ(m[2].str(), headtrack::to_string(p.mode)) << line;
      EXPECT_EQ(m[3].matched, p.valid) << line;
      if (m[3].matched) {
        ++with_position;
        EXPECT_NEAR(std::stod(m[3].str()), p.smoothed_mm.x, 6e-3) << line;
        EXPECT_NEAR(std::stod(m[4].str()), p.smoothed_mm.y, 6e-3) << line << ": the camera's y, not negated";
        EXPECT_NEAR(std::stod(m[5].str()), p.smoothed_mm.z, 6e-3) << line;
      }
      ++n;
    }
    EXPECT_EQ(n, 60) << rx.output();
    EXPECT_GT(with_position, 30) << rx.output();
  }
}

}  // namespace
}  // namespace headtrack
