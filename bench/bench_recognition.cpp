// Recognition on the held-out report split of the hard scenes (issue 13; sim/hard_scenes.hpp,
// sim/face_sets.hpp): nothing in the scan or the training was tuned on these faces or backgrounds.
//
//   bench_recognition [--results=bench/RESULTS.md] [--scenes=N] [--people=N] [--protocol-frames=N]
//                     [--skip-hit-rate] [--skip-protocol] [Google Benchmark flags]
//
// 1. The scan against the exhaustive scan: --scenes scenes (two camera images each), by face set and by
//    trained window height; the default scan and the previous default (best first) on the same scenes.
// 2. The thesis's recognizer-only protocol (5.3.2, track/recognition_protocol.hpp) for --people people
//    (0: every identity of the split), with 3-5 others in view and alone.
// 3. Google Benchmark: a recognition frame (both cameras, three levels; the tracker's scans, kept from
//    frame to frame) on one thread and on two (one camera each), and OpenCV's Haar and LBP cascades and
//    YuNet (stages/peers, OpenCV on one thread) on the same frames, at 320x240 and 640x480; ratios
//    against the scan on one thread.
// --results writes the tables between <!-- bench-recognition:begin --> and <!-- bench-recognition:end -->.
#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <numeric>
#include <opencv2/core/utility.hpp>
#include <string>
#include <thread>
#include <vector>

#include "net/training.hpp"
#include "peers/face_detector.hpp"
#include "profiling/machine.hpp"
#include "pyramid/pyramid.hpp"
#include "results_section.hpp"
#include "sim/face_sets.hpp"
#include "sim/hard_scenes.hpp"
#include "trials/recognition_check.hpp"
#include "trials/recognition_protocol.hpp"

namespace {

namespace fs = std::filesystem;
using namespace headtrack;

fs::path g_data;
sim::FaceSets g_sets;
std::string g_sections;  // the results text so far

// The frames of the timing benchmarks: `count` report scenes at one size, with their recognizers and
// pyramids, and the scans as the tracker keeps them.
struct TimedFrames {
  struct Frame {
    sim::HardScene scene;
    std::array<net::SomBank, 2> recognizer{net::SomBank(8, 8), net::SomBank(8, 8)};
    std::array<std::array<cv::Mat, eval::kCheckLevels>, 2> levels;
    std::array<std::vector<std::unique_ptr<scan::RecognitionScan>>, 2> scans;
  };
  std::vector<std::unique_ptr<Frame>> frames;
};

std::map<int, TimedFrames> g_timed;  // by width

TimedFrames& timed(int width) {
  auto it = g_timed.find(width);
  if (it != g_timed.end()) return it->second;
  TimedFrames t;
  sim::HardSceneMaker maker(g_sets, g_data);
  sim::HardSceneRequest req;
  req.vga_share = width == 640 ? 1 : 0;
  for (int i = 0; i < 20; ++i) {
    auto fp = std::make_unique<TimedFrames::Frame>();
    TimedFrames::Frame& f = *fp;
    f.scene = maker.make(900000 + static_cast<uint64_t>(i), 0, req);
    const cv::Size win = f.scene.window;
    const pyramid::Pyramid pyr(pyramid::PyramidConfig{f.scene.image, 1.2, eval::kCheckLevels - 1});
    for (size_t cam = 0; cam < 2; ++cam) {
      f.recognizer[cam] = net::train_recognizer(net::SomBank(win.width, win.height, f.scene.training[cam]));
      f.levels[cam][0] = f.scene.frame[cam];
      pyr.process(f.levels[cam][0], std::span<cv::Mat>(f.levels[cam].data() + 1, eval::kCheckLevels - 1));
      for (const cv::Mat& lv : f.levels[cam]) {
        f.scans[cam].push_back(std::make_unique<scan::RecognitionScan>(win.width, win.height, lv.size()));
        f.scans[cam].back()->scan(lv, f.recognizer[cam]);  // builds its sub-banks, as the first frame does
      }
    }
    t.frames.push_back(std::move(fp));
  }
  return g_timed.emplace(width, std::move(t)).first->second;
}

uint64_t recognize_camera(TimedFrames::Frame& f, size_t cam,
                          const scan::RecognitionParams& params = scan::RecognitionParams{}) {
  uint64_t sink = 0;
  for (size_t l = 0; l < eval::kCheckLevels; ++l) {
    const cv::Mat& lv = f.levels[cam][l];
    if (lv.cols < f.scene.window.width || lv.rows < f.scene.window.height) continue;
    sink += f.scans[cam][l]->scan(lv, f.recognizer[cam], params).sad;
  }
  return sink;
}

void bm_recognition(benchmark::State& state, int width, int threads, scan::SeedOrder order) {
  TimedFrames& t = timed(width);
  scan::RecognitionParams params;
  params.order = order;
  size_t i = 0;
  for (auto _ : state) {
    TimedFrames::Frame& f = *t.frames[i++ % t.frames.size()];
    if (threads == 1) {
      benchmark::DoNotOptimize(recognize_camera(f, 0, params) + recognize_camera(f, 1, params));
    } else {
      uint64_t a = 0;
      std::thread other([&] { a = recognize_camera(f, 1, params); });
      const uint64_t b = recognize_camera(f, 0, params);
      other.join();
      benchmark::DoNotOptimize(a + b);
    }
  }
}

void bm_peer(benchmark::State& state, int width, peers::PeerKind kind, peers::CascadeOptions co) {
  TimedFrames& t = timed(width);
  std::unique_ptr<peers::FaceDetector> d = kind == peers::PeerKind::kYuNet
                                               ? peers::make_yunet(peers::default_model(kind, g_data))
                                               : peers::make_cascade(kind, peers::default_model(kind), co);
  size_t i = 0;
  double faces = 0;
  for (auto _ : state) {
    const auto found = d->detect(t.frames[i++ % t.frames.size()]->scene.frame[0]);
    faces += static_cast<double>(found.size());
  }
  state.counters["faces"] = benchmark::Counter(faces / static_cast<double>(state.iterations()));
}

// Medians of the repetitions (or the single runs), ms per call, by benchmark name.
class Collecting : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> ms, cpu_ms;
  std::map<std::string, double> faces;
  int repetitions = 1;
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration && repetitions <= 1;
      if (!median && !single) continue;
      const std::string name = r.run_name.function_name;
      ms[name] = r.GetAdjustedRealTime() / 1e6;  // ns -> ms (Unit kNanosecond)
      cpu_ms[name] = r.GetAdjustedCPUTime() / 1e6;
      auto it = r.counters.find("faces");
      if (it != r.counters.end()) faces[name] = it->second;
    }
  }
};

std::string timing_table(const Collecting& c) {
  std::string t = fmt::format(
      "### Recognition frame and peer detectors (Google Benchmark)\n\nMachine: {}. 20 report-split scenes "
      "per "
      "size (one camera image each for the peers, both for the scan), medians of the repetitions, wall time "
      "per frame. `scan, 1 thread`: both cameras' three-level scans one after the other (the serial "
      "runner's work); `best_first_scan_1thread`: the same with the previous default scan (best first); "
      "`scan, 2 threads`: one camera per thread (the graph runs the six scans as tasks on "
      "its "
      "two threads; its CPU column is the left camera's thread only). Wall time on this shared machine is "
      "mostly waiting for a core when the load is over 2: the CPU column is the work. Peers with OpenCV on "
      "one thread (cv::setNumThreads(1)): Haar "
      "(haarcascade_frontalface_default, stages/peers defaults: equalized, scale 1.1, 3 neighbours; and "
      "scale 1.2 with 36 px smallest), LBP (lbpcascade_frontalface_improved, as is and on the image x2: "
      "its smallest window is 45 px), YuNet (yunet_n_640_640, letterboxed). None of the peers tells the "
      "user from anyone else.\n\n"
      "| size | detector | wall ms per frame | x the scan (1 thread), wall | CPU ms per frame (this "
      "thread) | x the scan (1 thread), CPU | faces found per frame |\n|---|---|---:|---:|---:|---:|---:|\n",
      profiling::describe_machine());
  for (const int width : {320, 640}) {
    const std::string size = fmt::format("{}x{}", width, width * 3 / 4);
    const std::string base_name = "recognition/" + size + "/scan_1thread";
    const auto base = c.ms.find(base_name);
    const auto cpu_base = c.cpu_ms.find(base_name);
    for (const auto& [name, ms] : c.ms) {
      if (name.find("/" + size + "/") == std::string::npos) continue;
      const std::string who = name.substr(name.rfind('/') + 1);
      const auto f = c.faces.find(name);
      const double cpu = c.cpu_ms.at(name);
      t += fmt::format("| {} | {} | {:.3f} | {:.1f} | {:.3f} | {:.1f} | {} |\n", size, who, ms,
                       base != c.ms.end() && base->second > 0 ? ms / base->second : 0.0, cpu,
                       cpu_base != c.cpu_ms.end() && cpu_base->second > 0 ? cpu / cpu_base->second : 0.0,
                       f != c.faces.end() ? fmt::format("{:.1f}", f->second) : std::string("-"));
    }
  }
  return t;
}

void hit_rate(int scenes) {
  sim::HardSceneMaker maker(g_sets, g_data);
  eval::RecognitionCheck check;
  eval::CheckTally screened, best_first;
  scan::RecognitionParams old;
  old.order = scan::SeedOrder::kBestFirst;
  for (int i = 0; i < scenes; ++i) {
    const sim::HardScene s = maker.make(500000 + static_cast<uint64_t>(i));
    const eval::ExhaustiveResults ex = check.exhaustive(s);
    screened.add(s, check.check(s, scan::RecognitionParams{}, &ex));
    best_first.add(s, check.check(s, old, &ex));
    if ((i + 1) % 50 == 0) fmt::print(stderr, "hit rate: {} of {} scenes\n", i + 1, scenes);
  }
  std::string t = fmt::format(
      "### The scan against the exhaustive scan (report split)\n\n{} scenes of the report split (seeds "
      "500000-{}), {} camera images: the scan's best window over the three levels within 1 px (and at the "
      "same level) of the exhaustive scan's; the exhaustive best on the user: within w/10, h/10 of the "
      "user's true centre. CPU time: this thread, the three levels of one camera image.\n\n"
      "**Screened scan (the default)**\n\n{}\n**Best-first scan (the previous default), the same "
      "scenes**\n\n{}\n",
      scenes, 500000 + scenes - 1, 2 * scenes, screened.table(), best_first.table());
  if (!screened.misses().empty()) {
    t += "Misses of the screened scan:\n\n";
    for (const auto& m : screened.misses()) t += "- " + m + "\n";
    t += "\n";
  }
  fmt::print("{}", t);
  g_sections += t;
}

void protocol(int people, int frames) {
  std::vector<int> who(g_sets.people.size());
  std::iota(who.begin(), who.end(), 0);
  if (people > 0 && people < static_cast<int>(who.size())) {
    // An even spread over the split's sets (they are listed set by set).
    std::vector<int> pick;
    pick.reserve(static_cast<size_t>(people));
    for (int k = 0; k < people; ++k)
      pick.push_back(who[static_cast<size_t>(k) * who.size() / static_cast<size_t>(people)]);
    who = pick;
  }
  eval::ProtocolOptions with;
  with.frames = frames;
  eval::ProtocolOptions alone = with;
  alone.min_others = alone.max_others = 0;
  const eval::ProtocolResult a = eval::run_recognizer_protocol(g_sets, g_data, who, with);
  const eval::ProtocolResult b = eval::run_recognizer_protocol(g_sets, g_data, who, alone);
  const std::string t = fmt::format(
      "### Recognizer-only protocol (thesis 5.3.2, report split)\n\n{} people, one run each of {} frames "
      "(320x240): a profile from the person's training, then every frame recognized afresh (both cameras, "
      "three levels, background test against the empty rig, recognition threshold {:.0f} %). A run fails on "
      "any false positive (a lock off the user: the wrong face or a non-face). Thesis: 6.6-16 % error with "
      "others (30 people), 3.3 % alone (0 % after retraining). Goal: at most 1 % with others, 0 % alone.\n\n"
      "**With 3-5 others in view**\n\n{}\n**Alone**\n\n{}\n",
      who.size(), frames, with.tracker.recognition_threshold, eval::protocol_table(a),
      eval::protocol_table(b));
  fmt::print("{}", t);
  g_sections += t;
}

}  // namespace

int main(int argc, char** argv) {
  std::string results;
  int scenes = 500, people = 0, protocol_frames = 30;
  bool do_hit = true, do_protocol = true;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--results=", 0) == 0) {
      results = a.substr(10);
    } else if (a.rfind("--scenes=", 0) == 0) {
      scenes = std::stoi(a.substr(9));
    } else if (a.rfind("--people=", 0) == 0) {
      people = std::stoi(a.substr(9));
    } else if (a.rfind("--protocol-frames=", 0) == 0) {
      protocol_frames = std::stoi(a.substr(18));
    } else if (a == "--skip-hit-rate") {
      do_hit = false;
    } else if (a == "--skip-protocol") {
      do_protocol = false;
    } else {
      args.push_back(argv[i]);
    }
  }
  const char* data_env = std::getenv("HEADTRACK_DATA");
  g_data = data_env != nullptr ? fs::path(data_env) : fs::path(HEADTRACK_DATA_DEFAULT);
  g_sets = sim::load_face_sets(g_data, sim::FaceSplit::kReport);
  for (const auto& m : g_sets.missing) fmt::print(stderr, "bench_recognition: left out: {}\n", m);
  if (g_sets.people.empty()) {
    fmt::print(stderr, "bench_recognition: no faces of the report split under {} (set HEADTRACK_DATA)\n",
               g_data.string());
    return 1;
  }
  try {
    if (do_hit) hit_rate(scenes);
    if (do_protocol) protocol(people, protocol_frames);
    cv::setNumThreads(1);
    for (const int width : {320, 640}) {
      const std::string size = fmt::format("{}x{}", width, width * 3 / 4);
      benchmark::RegisterBenchmark(("recognition/" + size + "/scan_1thread").c_str(), bm_recognition, width,
                                   1, scan::SeedOrder::kScreened);
      benchmark::RegisterBenchmark(("recognition/" + size + "/best_first_scan_1thread").c_str(),
                                   bm_recognition, width, 1, scan::SeedOrder::kBestFirst);
      benchmark::RegisterBenchmark(("recognition/" + size + "/scan_2threads").c_str(), bm_recognition, width,
                                   2, scan::SeedOrder::kScreened);
      peers::CascadeOptions fast;
      fast.scale_factor = 1.2;
      fast.min_size = {36, 36};
      peers::CascadeOptions x2;
      x2.upscale = 2;
      benchmark::RegisterBenchmark(("peer/" + size + "/haar").c_str(), bm_peer, width, peers::PeerKind::kHaar,
                                   peers::CascadeOptions{});
      benchmark::RegisterBenchmark(("peer/" + size + "/haar_s1.2_min36").c_str(), bm_peer, width,
                                   peers::PeerKind::kHaar, fast);
      benchmark::RegisterBenchmark(("peer/" + size + "/lbp").c_str(), bm_peer, width, peers::PeerKind::kLbp,
                                   peers::CascadeOptions{});
      benchmark::RegisterBenchmark(("peer/" + size + "/lbp_x2").c_str(), bm_peer, width,
                                   peers::PeerKind::kLbp, x2);
      benchmark::RegisterBenchmark(("peer/" + size + "/yunet").c_str(), bm_peer, width,
                                   peers::PeerKind::kYuNet, peers::CascadeOptions{});
    }
    int n = static_cast<int>(args.size());
    benchmark::Initialize(&n, args.data());
    if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
    Collecting rep;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("--benchmark_repetitions=", 0) == 0) rep.repetitions = std::max(1, std::stoi(a.substr(24)));
    }
    benchmark::RunSpecifiedBenchmarks(&rep);
    g_sections += timing_table(rep);
    if (!results.empty()) {
      headtrack::bench::write_results_section(results, "bench-recognition",
                                              "## Recognition (bench/bench_recognition)\n\n" + g_sections);
      fmt::print("wrote {}\n", results);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "bench_recognition: {}\n", e.what());
    return 1;
  }
  benchmark::Shutdown();
  return 0;
}
