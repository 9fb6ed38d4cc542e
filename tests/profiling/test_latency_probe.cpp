// The latency probe's parts without cameras: the flip detector's rule (half-way in both images, the old
// level seen first, a drop before the change voids the input latency), the report's files, the square's
// page and calls over real sockets, and the command's refusals of bad flags (exit 2).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <thread>

#include "../view/http_client.hpp"
#include "engine/core/latency_record.hpp"
#include "engine/view/probe_square.hpp"
#include "profiling/latency_probe.hpp"
#include "support/test_support.hpp"

namespace headtrack::profiling {
namespace {

using ::testing::HasSubstr;

ProbeLevels levels() {
  ProbeLevels l;
  l.black[0] = 20;
  l.white[0] = 220;
  l.black[1] = 40;
  l.white[1] = 200;
  return l;
}

// A pair as read (output_ms < 0) or as output.
ProbeSample sample(int64_t id, int64_t t_ms, float left, float right, int64_t output_ms = -1) {
  ProbeSample s;
  s.frame_id = id;
  s.arrival_ns = t_ms * 1'000'000;
  s.output = output_ms >= 0;
  s.output_ns = output_ms * 1'000'000;
  s.level[0] = left;
  s.level[1] = right;
  return s;
}

ProbeFlip flip(bool white, int64_t t_ms) {
  ProbeFlip f;
  f.flip = 1;
  f.white = white;
  f.commanded_ns = t_ms * 1'000'000;
  return f;
}

TEST(FlipDetector, TheFirstPairPastHalfWayInBothImagesAfterTheCommandShowsTheFlip) {
  FlipDetector d(levels());
  EXPECT_FALSE(d.feed(sample(0, 5, 25, 45)));
  EXPECT_TRUE(d.settled(false));
  EXPECT_FALSE(d.settled(true));
  d.command(flip(true, 10));
  // Arrived before the command (white already: it cannot be the flip's).
  EXPECT_FALSE(d.feed(sample(1, 9, 210, 190)));
  EXPECT_FALSE(d.feed(sample(2, 12, 200, 110)));  // right 0.44 of the way: not yet
  EXPECT_FALSE(d.feed(sample(3, 14, 121, 121)));  // left 0.505, right 0.506: both past half-way
  EXPECT_EQ(d.flip().frame_id, 3);
  EXPECT_EQ(d.flip().input_ns, 4'000'000);
  EXPECT_TRUE(d.pending());       // its output is still to come
  EXPECT_FALSE(d.settled(true));  // half-way is not the settled white level
  EXPECT_FALSE(d.feed(sample(4, 16, 180, 170)));
  EXPECT_TRUE(d.settled(true));
  // The outputs: pair 2 (not changed yet), then pair 3.
  EXPECT_FALSE(d.feed(sample(2, 12, 200, 110, 15)));
  EXPECT_TRUE(d.feed(sample(3, 14, 121, 121, 17)));
  EXPECT_FALSE(d.pending());
  EXPECT_TRUE(d.flip().seen);
  EXPECT_EQ(d.flip().output_frame_id, 3);
  EXPECT_EQ(d.flip().end_to_end_ns, 7'000'000);
}

TEST(FlipDetector, ToBlackBothImagesMustBeBelowHalfWay) {
  FlipDetector d(levels());
  d.feed(sample(0, 5, 215, 195));
  EXPECT_TRUE(d.settled(true));
  d.command(flip(false, 10));
  EXPECT_FALSE(d.feed(sample(1, 11, 100, 130)));  // left below, right 0.56
  EXPECT_FALSE(d.feed(sample(2, 13, 100, 110)));
  EXPECT_EQ(d.flip().input_ns, 3'000'000);
  EXPECT_TRUE(d.feed(sample(2, 13, 100, 110, 14)));
}

TEST(FlipDetector, WhenTheFirstChangedPairIsDroppedAtTheHeadTheNextOutputCarriesTheChange) {
  FlipDetector d(levels());
  d.feed(sample(0, 5, 25, 45));
  d.command(flip(true, 10));
  d.feed(sample(1, 11, 25, 45));
  d.feed(sample(2, 13, 215, 195));  // read (input latency 3 ms), then dropped: never output
  d.feed(sample(3, 15, 215, 195));
  EXPECT_EQ(d.flip().input_ns, 3'000'000);
  EXPECT_FALSE(d.feed(sample(1, 11, 25, 45, 12)));
  EXPECT_TRUE(d.feed(sample(3, 15, 215, 195, 18)));
  EXPECT_EQ(d.flip().frame_id, 2);
  EXPECT_EQ(d.flip().output_frame_id, 3);
  EXPECT_EQ(d.flip().end_to_end_ns, 8'000'000);
}

TEST(ProbeReport, PrintsAndWritesTheDistributions) {
  ProbeReport r;
  r.levels = levels();
  r.camera_fps = 200;
  for (int i = 0; i < 3; ++i) {
    ProbeFlip f = flip(i % 2 == 0, 0);
    f.flip = i + 1;
    f.seen = true;
    f.frame_id = f.output_frame_id = 10 * i;
    f.input_ns = (20 + i) * 1'000'000;
    f.end_to_end_ns = f.input_ns + 1'500'000;
    r.flips.push_back(f);
  }
  r.seen = 3;
  r.input = summarize({20'000'000, 21'000'000, 22'000'000});
  r.end_to_end = summarize({21'500'000, 22'500'000, 23'500'000});
  const std::string text = r.text();
  EXPECT_THAT(text, HasSubstr("3 flips, 3 seen, 0 missed"));
  EXPECT_THAT(text, HasSubstr("median 21.00 ms"));
  EXPECT_THAT(text, HasSubstr("73.5 +- 10 ms"));
  const std::string csv = r.csv();
  EXPECT_THAT(csv, HasSubstr("flip,colour,seen,frame,output_frame,input_ms,end_to_end_ms,page_ms"));
  EXPECT_THAT(csv, HasSubstr("2,black,1,10,10,21.000,22.500,,"));
  const std::string yaml = r.yaml();
  EXPECT_THAT(yaml, HasSubstr("input_latency_ms:\n  count: 3\n  median: 21.000\n"));
  EXPECT_THAT(yaml, HasSubstr("page_ms:\n  count: 0\n"));
}

std::string get(int port, const std::string& path, int* status) {
  test::HttpSocket s(port);
  EXPECT_TRUE(s.connected());
  EXPECT_TRUE(s.get(path));
  s.read_all();
  *status = s.status();
  return s.body();
}

int post(int port, const std::string& path) {
  test::HttpSocket s(port);
  const std::string req =
      "POST " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 0\r\nConnection: close\r\n\r\n";
  EXPECT_TRUE(s.send_raw(req));
  s.read_all();
  return s.status();
}

TEST(ProbeSquare, ServesTheSquareAndItsFlipsAndTakesThePagesReports) {
  engine::view::ProbeSquare square({"127.0.0.1", 0});
  int status = 0;
  EXPECT_THAT(get(square.port(), "/", &status), HasSubstr("headtrack latency probe"));
  EXPECT_EQ(status, 200);
  EXPECT_TRUE(square.wait_for_page(std::chrono::milliseconds(0)) == false);
  // Nothing yet: the long poll answers flip 0 after its wait, and the page has asked.
  EXPECT_THAT(get(square.port(), "/api/probe?after=0", &status), HasSubstr(R"("flip":0)"));
  EXPECT_TRUE(square.wait_for_page(std::chrono::milliseconds(0)));
  // A waiting request is answered as soon as the flip comes.
  std::string answer;
  std::thread waiter([&] {
    int st = 0;
    answer = get(square.port(), "/api/probe?after=0", &st);
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  square.show(1, true);
  waiter.join();
  EXPECT_THAT(answer, HasSubstr(R"("flip":1,"white":true,"done":false)"));
  EXPECT_FALSE(square.shown_ns(1));
  const int64_t before = engine::steady_now_ns();
  EXPECT_EQ(post(square.port(), "/api/probe/shown?flip=1"), 204);
  ASSERT_TRUE(square.shown_ns(1));
  EXPECT_GE(*square.shown_ns(1), before);
  EXPECT_EQ(post(square.port(), "/api/probe/shown?flip=7"), 204);  // not made yet: ignored
  EXPECT_FALSE(square.shown_ns(7));
  EXPECT_EQ(post(square.port(), "/api/probe/shown?flip=x"), 400);
  get(square.port(), "/api/probe?after=-5", &status);
  EXPECT_EQ(status, 400);
  get(square.port(), "/api/state", &status);  // the view's endpoints are not the probe's
  EXPECT_EQ(status, 404);
  get(square.port(), "/../etc/passwd", &status);
  EXPECT_EQ(status, 404);
  square.finish();
  EXPECT_THAT(get(square.port(), "/api/probe?after=1", &status), HasSubstr(R"("done":true)"));
}

test::CommandResult probe(const std::string& args) {
  return test::run_command("'" + test::headtrack_binary().string() + "' latency-probe " + args);
}

TEST(LatencyProbeCli, BadFlagsAreClearErrors) {
  const std::string base = "--user u --profiles p --calib c.yml ";
  struct Case {
    std::string args, message;
  };
  for (const Case& c : std::vector<Case>{
           {base + "--input some/recording", "--input: the latency probe needs live cameras"},
           {base + "--input aravis:a,b --flips 0", "--flips"},
           {base + "--input aravis:a,b --region 1.5", "--region"},
           {base + "--input aravis:a,b --view 127.0.0.1:99999", "--view"},
           {base + "--input aravis:a,b --csv out.txt --yaml out.txt", "--csv and --yaml both name"},
       }) {
    const auto r = probe(c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.output;
    EXPECT_THAT(r.output, HasSubstr(c.message)) << c.args;
  }
  const auto help = probe("--help");
  EXPECT_EQ(help.status, 0);
  EXPECT_THAT(help.output, HasSubstr("monitor's own latency"));
}

}  // namespace
}  // namespace headtrack::profiling
