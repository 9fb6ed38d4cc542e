// `headtrack latency-probe`: the thesis's latency probe (5.3.6, Sandin's method) for live cameras. A page
// (engine/view/probe_square.hpp) fills a browser window with a square that the probe flips black/white;
// the cameras look at it; the tracker runs as `track` runs it; for each flip the probe times the first
// pair of frames showing the change (input latency) and that pair's pose packet (end to end), and
// reports both as distributions (profiling/latency_probe.hpp), printed and written as CSV and YAML.
#include <fmt/format.h>

#include <atomic>
#include <cstdio>

#include "cli.hpp"
#include "engine/flow/session.hpp"
#include "engine/output/udp_sender.hpp"
#include "engine/view/probe_square.hpp"
#include "input/open_input.hpp"
#include "interrupt.hpp"
#include "io/atomic_file.hpp"
#include "log.hpp"
#include "profiling/latency_probe.hpp"
#include "track/tracker.hpp"
#include "tracking_session.hpp"

namespace headtrack::app {
namespace {

struct ProbeArgs {
  std::string input, user, profiles, config, calib, shading, udp = "127.0.0.1:4242", udp_headtrack,
                                                             view = "127.0.0.1:8080", csv, yaml;
  bool no_udp = false;
  double fps = 0;
  int realtime = 0;
  int wait_page_s = 300;
  profiling::ProbeOptions probe;
};

std::atomic<profiling::LatencyProbe*> g_probe{nullptr};
void stop_latency_probe() {
  if (auto* p = g_probe.load()) p->request_stop();  // an atomic store: signal-safe
}

// The page's square as the probe's display.
class PageDisplay final : public profiling::ProbeDisplay {
 public:
  explicit PageDisplay(engine::view::ProbeSquare& square) : square_(square) {}
  void show(int64_t flip, bool white, int64_t) override { square_.show(flip, white); }
  std::optional<int64_t> shown_ns(int64_t flip) const override { return square_.shown_ns(flip); }

 private:
  engine::view::ProbeSquare& square_;
};

void run_latency_probe(ProbeArgs& a) {
  if (!input::is_camera_input(a.input))
    throw UsageError(
        "--input: the latency probe needs live cameras (NAME:LEFT,RIGHT, e.g. aravis:A,B), not " + a.input);
  std::vector<std::pair<std::string, std::filesystem::path>> outputs;
  if (!a.csv.empty()) outputs.emplace_back("--csv", a.csv);
  if (!a.yaml.empty()) outputs.emplace_back("--yaml", a.yaml);
  try {
    io::check_distinct_outputs(outputs);
  } catch (const io::InputError& e) {
    throw UsageError(e.what());
  }
  engine::view::Address address;
  try {
    address = engine::view::parse_address(a.view);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--view ") + e.what());
  }

  engine::flow::SessionDescription d = tracking_session(a);
  d.graph.capture_priority = a.realtime;
  d.graph.worker_priority = a.realtime > 0 ? std::max(1, a.realtime - 1) : 0;
  a.probe.log = [](const std::string& line) { log::info_line("latency probe: " + line); };
  profiling::LatencyProbe probe(a.probe);
  d.tap = probe.tap();

  std::optional<engine::view::ProbeSquare> square;
  try {
    square.emplace(address);
  } catch (const std::runtime_error& e) {
    throw Error(e.what());
  }
  engine::flow::Session session(d);
  fmt::print(
      "latency probe: open {} on the monitor the cameras look at (click it for full screen) and point both "
      "cameras at it, close enough that it fills their view\n",
      square->url());
  std::fflush(stdout);
  profiling::ProbeReport report;
  {
    InterruptGuard signals(&stop_latency_probe);
    g_probe.store(&probe);
    bool page = false;
    for (int s = 0; s < a.wait_page_s && !interrupted() && !page; ++s)
      page = square->wait_for_page(std::chrono::seconds(1));
    if (!page) {
      g_probe.store(nullptr);
      if (interrupted()) return;
      throw Error(fmt::format("latency probe: nobody opened {} within {} s (--wait-page)", square->url(),
                              a.wait_page_s));
    }
    fmt::print("latency probe: the page is open; measuring the black and white levels, then {} flips\n",
               a.probe.flips);
    std::fflush(stdout);
    PageDisplay display(*square);
    try {
      report = probe.run(session, display);
    } catch (const profiling::ProbeError& e) {
      g_probe.store(nullptr);
      throw Error(std::string("latency probe: ") + e.what());
    }
    g_probe.store(nullptr);
  }
  square->finish();
  fmt::print("{}", report.text());
  if (!report.session.udp.empty()) fmt::print("{}", report.session.udp);
  if (interrupted())
    fmt::print("interrupted by {}: the report holds the {} flips made\n", interrupt_name(),
               report.flips.size());
  if (!a.csv.empty()) {
    io::write_file_atomically(a.csv, report.csv());
    fmt::print("flips: {}\n", a.csv);
  }
  if (!a.yaml.empty()) {
    io::write_file_atomically(a.yaml, report.yaml());
    fmt::print("summary: {}\n", a.yaml);
  }
}

void add_latency_probe_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "latency-probe",
      "Measure the cameras' input latency and the tracker's end-to-end latency with a flipping square "
      "(thesis 5.3.6, Sandin's method)");
  cmd->footer(
      "How: open the printed page on a monitor, full screen, and point both cameras at it, close enough "
      "that it fills their view (a fixed exposure that saturates neither black nor white). The probe "
      "measures the black and the white level, then flips the square --flips times at random intervals and "
      "times each flip from the moment it commands it:\n"
      "  input       until the first pair of frames showing the change is in this host's memory (both "
      "images' central --region past half-way between the black and the white level; the old level must "
      "have been seen past three quarters before each flip)\n"
      "  end to end  until the first pose showing it left (its headtrack packet sent over UDP, as `track` "
      "sends it; the tracker runs on the profile and finds no face, so no opentrack packet goes)\n"
      "  page        until the page reported drawing it (the browser's share)\n"
      "Included in input and end to end: the browser's drawing, the compositor, the monitor's own latency "
      "(scan-out, pixel response), the wait for the camera's next exposure (up to one frame period), "
      "exposure, readout, transfer. Not separable: the monitor's share (only the page's report is "
      "known). Input looks at every pair read, end to end at the poses sent (a pair dropped at the head "
      "when the tracker is busy: the next one carries the change out). Thesis: 73.5 +- 10 "
      "ms input, 82.5 ms end to end.");
  auto a = std::make_shared<ProbeArgs>();
  cmd->add_option("--input", a->input,
                  "Live cameras: NAME:LEFT,RIGHT (e.g. aravis:192.168.1.10,192.168.1.11)")
      ->required();
  cmd->add_option("--user", a->user, "The trained user (the tracker runs on their profile)")->required();
  cmd->add_option("--profiles", a->profiles, "The profiles folder")->required();
  cmd->add_option("--calib", a->calib, "Stereo calibration of the cameras")->required();
  cmd->add_option("--shading", a->shading, "Shading calibration folder (headtrack calibrate shading)");
  cmd->add_option("--config", a->config, "Tracker thresholds and ranges (YAML; `headtrack config defaults`)");
  cmd->add_option("--view", a->view,
                  "Serve the square's page on [HOST:]PORT (0.0.0.0:PORT for a monitor on another machine)")
      ->capture_default_str();
  cmd->add_option("--flips", a->probe.flips, "Flips measured")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--interval", a->probe.interval_ms,
                  "Milliseconds between flips (each drawn from INTERVAL to 1.5 x INTERVAL)")
      ->check(CLI::Range(10, 60000))
      ->capture_default_str();
  cmd->add_option("--settle", a->probe.settle_ms,
                  "Milliseconds over which each level is measured at the start")
      ->check(CLI::Range(50, 60000))
      ->capture_default_str();
  cmd->add_option("--timeout", a->probe.timeout_ms,
                  "Milliseconds after which a flip not seen is missed (and an old level not settled fails)")
      ->check(CLI::Range(10, 60000))
      ->capture_default_str();
  cmd->add_option("--region", a->probe.region,
                  "Central fraction (width and height) of each image that counts")
      ->check(CLI::Range(0.05, 1.0))
      ->capture_default_str();
  cmd->add_option("--min-contrast", a->probe.min_contrast,
                  "Gray levels the white level must lie above the black one, each camera")
      ->check(CLI::Range(1.0, 255.0))
      ->capture_default_str();
  cmd->add_option("--max-missed", a->probe.max_missed, "Flips not seen before the probe gives up")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  cmd->add_option("--seed", a->probe.seed, "Seed of the intervals' draw")->capture_default_str();
  cmd->add_option("--wait-page", a->wait_page_s, "Seconds to wait for the page to be opened")
      ->check(CLI::Range(1, 86400))
      ->capture_default_str();
  cmd->add_option("--csv", a->csv, "Write one row per flip to this CSV file");
  cmd->add_option("--yaml", a->yaml, "Write the distributions to this YAML file");
  cmd->add_option("--fps", a->fps, "Frame rate the cameras are set to (default 200)")
      ->check(CLI::Range(0.1, 100000.0));
  cmd->add_option("--realtime", a->realtime,
                  "Run the threads that receive and read the frames SCHED_FIFO at this priority, the graph's "
                  "workers one below (1-99; root), as track --realtime does")
      ->check(CLI::Range(1, 99));
  cmd->add_option("--udp", a->udp, "Where the opentrack packet goes (HOST:PORT)")->capture_default_str();
  cmd->add_option("--udp-headtrack", a->udp_headtrack, "Where the headtrack packet goes (default: port + 1)");
  cmd->add_flag("--no-udp", a->no_udp,
                "Send nothing over UDP (end to end is then until the output stage's end)");
  cmd->callback([a] { run_latency_probe(*a); });
}

const CommandRegistration kLatencyProbeRegistration{95, add_latency_probe_command};

}  // namespace
}  // namespace headtrack::app
