#include "engine/flow/session.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "engine/core/threading.hpp"
#include "io/atomic_file.hpp"
#include "track/lamstar_recognizer.hpp"

namespace headtrack::engine::flow {
namespace fs = std::filesystem;

// The source the runners read: the session's input, ending at the next read once request_stop() was
// called (a live source is told as well, so a read that waits for the cameras returns at once).
class Session::StoppableSource final : public io::FrameSource {
 public:
  StoppableSource(io::FrameSource& in, const std::atomic<bool>& stop) : in_(in), stop_(stop) {}
  cv::Size size() const override { return in_.size(); }
  double fps() const override { return in_.fps(); }
  int64_t frame_count() const override { return in_.frame_count(); }
  std::string describe() const override { return in_.describe(); }
  bool read(cv::Mat& left, cv::Mat& right, io::FrameInfo& info) override {
    return !stop_.load(std::memory_order_relaxed) && in_.read(left, right, info);
  }

 private:
  io::FrameSource& in_;
  const std::atomic<bool>& stop_;
};

capture::RoiPlanner make_roi_planner(const track::Rig& rig, const track::TrackerConfig& config,
                                     cv::Size frame, int margin, int lead_frames) {
  capture::RoiPlannerOptions o;
  o.frame = frame;
  o.margin_px = margin;
  o.lead_frames = lead_frames;
  const double fb = rig.rectification.focal_px * rig.rectification.baseline;
  o.min_disparity = fb / config.max_depth_mm;
  o.max_disparity = fb / config.min_depth_mm;
  o.disparity_margin = 2.0 * config.disparity_margin;
  const auto& r = rig.rectification;
  if (!rig.left->rectifies()) return capture::RoiPlanner(o);
  return capture::RoiPlanner(o, capture::RectifiedToRaw(r.map1x, r.map1y),
                             capture::RectifiedToRaw(r.map2x, r.map2y));
}

Session::Session(const SessionDescription& description) : d_(description) {
  input_ = input::open_input(d_.input, d_.input_options);
  live_ = input_.live;
  if (d_.pace > 0) {
    if (live_ != nullptr || input_.source->frame_count() < 0)
      throw io::InputError("--pace replays a recording at its own rate; live cameras keep theirs: " +
                           d_.input);
    io::PaceOptions po;
    po.speed = d_.pace;
    auto paced = std::make_unique<io::PacedSource>(std::move(input_.source), po);
    paced_ = paced.get();
    input_.source = std::move(paced);
  }
  source_ = input_.source.get();
  owned_rig_.emplace(track::open_rig(d_.input, source_->size(), d_.calib, d_.shading));
  rig_ = &*owned_rig_;
  for (const std::string& user : session_users(d_.profiles, d_.user)) {
    owned_profiles_.push_back(
        std::make_unique<track::Profile>(track::load_profile(d_.profiles, user, rig_->id)));
    users_.push_back(owned_profiles_.back().get());
  }
  profile_ = users_.front();
  // Loaded before any output is opened: a missing or bad model leaves nothing behind.
  std::unique_ptr<track::Recognizer> recognizer;
  if (d_.lamstar_recognizer && users_.size() > 1)
    throw io::InputError("the LAMSTAR recognizer tracks one user, not several (--user " + d_.user + ")");
  if (d_.lamstar_recognizer) recognizer = track::load_lamstar_recognizer(d_.profiles, *profile_);
  build(track::load_background(d_.profiles, source_->size()));
  if (recognizer) tracker_->set_recognizer(std::move(recognizer));
}

Session::Session(io::FrameSource& source, track::Rig& rig, const track::Profile& profile,
                 std::optional<track::Background> background, const SessionDescription& description)
    : Session(source, rig, std::vector<const track::Profile*>{&profile}, std::move(background), description) {
}

Session::Session(io::FrameSource& source, track::Rig& rig, std::vector<const track::Profile*> users,
                 std::optional<track::Background> background, const SessionDescription& description)
    : d_(description), source_(&source), rig_(&rig), users_(std::move(users)) {
  if (users_.empty()) throw std::invalid_argument("session: no user");
  profile_ = users_.front();
  build(std::move(background));
}

std::vector<std::string> session_users(const fs::path& profiles, const std::string& spec) {
  std::vector<std::string> users;
  if (spec == "all") {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(profiles, ec)) {
      const std::string name = e.path().filename().string();
      if (e.is_directory() && track::valid_user_name(name) && fs::exists(e.path() / "profile.yml"))
        users.push_back(name);
    }
    if (ec) throw io::InputError("'" + profiles.string() + "': " + ec.message());
    std::sort(users.begin(), users.end());
    if (users.empty())
      throw io::InputError("--user all: '" + profiles.string() +
                           "' holds no user's profile (train one first)");
    return users;
  }
  try {
    return parse_user_list(spec);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("--user '" + spec + "': " + e.what());
  }
}

std::vector<std::string> parse_user_list(const std::string& spec) {
  std::vector<std::string> users;
  std::size_t i = 0;
  while (true) {
    const std::size_t j = std::min(spec.find(',', i), spec.size());
    const std::string name = spec.substr(i, j - i);
    if (!track::valid_user_name(name))
      throw std::invalid_argument("'" + name.substr(0, 64) +
                                  "' is not a user name (letters, digits, '-', '_', '.'; a list is a,b,c)");
    if (std::find(users.begin(), users.end(), name) != users.end())
      throw std::invalid_argument("'" + name + "' is named twice");
    users.push_back(name);
    if (j == spec.size()) break;
    i = j + 1;
  }
  return users;
}

Session::~Session() = default;

void Session::build(std::optional<track::Background> background) {
  const bool live = source_->frame_count() < 0;
  d_.graph.run_mode = live ? RunMode::live : RunMode::replay;
  if (d_.roi_margin >= 0) {
    if (live_ == nullptr || !live_->supports_regions())
      throw io::InputError("regions of interest need two live cameras (NAME:LEFT,RIGHT), not " +
                           source_->describe());
    if (d_.serial) throw io::InputError("regions of interest need the flow graph, not the serial runner");
  }
  tracker_ = std::make_unique<track::Tracker>(users_, d_.tracker, rig_->rectification.Q, source_->size(),
                                              std::move(background));
  if (d_.max_users != 1) {
    if (d_.max_users < 1 || d_.max_users > static_cast<int>(users_.size()))
      throw io::InputError(fmt::format("{} users at once, but {} user{} loaded (--user {})", d_.max_users,
                                       users_.size(), users_.size() == 1 ? " is" : "s are", d_.user));
    if (d_.lamstar_recognizer)
      throw io::InputError("the LAMSTAR recognizer tracks one user, not several at once");
    tracker_->set_max_users(d_.max_users);
  }
  // Two outputs of one name would each replace the other's file.
  io::check_distinct_outputs(
      {{"the poses file", d_.poses.value_or("")}, {"the latency log", d_.latency_log.value_or("")}});
  if (d_.udp) {
    udp_.emplace(*d_.udp);  // the sockets connect here: a destination they cannot reach is refused now
    if (d_.udp_warning) udp_->set_warning(d_.udp_warning);
  }
  if (d_.dds) {
    output::DdsOutputConfig c = *d_.dds;
    if (c.user.empty()) c.user = profile_->user;
    dds_.emplace(c);
  }
  if (d_.latency_log) {
    LatencyLogOptions lo;
    lo.source = d_.source_name.empty() ? source_->describe() : d_.source_name;
    lo.run_mode = d_.graph.run_mode;
    if (d_.camera_clock_is_host) {
      lo.camera_clock_is_host = true;
      lo.camera_offset_ns = host_realtime_offset_ns();
    }
    latency_.emplace(*d_.latency_log, lo);
  }
  if (d_.poses) {
    std::vector<std::string> names;
    for (const track::Profile* u : users_) names.push_back(u->user);
    csv_.emplace(*d_.poses, std::move(names));
  }
  if (d_.predict) {
    prediction::PredictorConfig pc = *d_.predict;
    // The median's lag the smoothed positions carry: (n - 1) / 2 frames for the tracker's window.
    pc.smoothing_lag_frames = (d_.tracker.smoothing_window - 1) / 2.0;
    predictor_.emplace(pc);
  }
  if (d_.roi_margin >= 0) {
    // The frames in flight when a region is set were read with the old one: the planner looks past them.
    regions_.emplace(
        make_roi_planner(*rig_, d_.tracker, source_->size(), d_.roi_margin, d_.graph.tokens + 1));
    live_->set_region_feedback(&*regions_);
  }
  stoppable_ = std::make_unique<StoppableSource>(*source_, stop_);
  if (d_.tap) tap_ = d_.tap(*this);
}

int64_t Session::expected_frames() const {
  const int64_t n = source_->frame_count();
  if (n < 0) return -1;
  return d_.max_frames >= 0 ? std::min(n, d_.max_frames) : n;
}

void Session::request_stop() {
  stop_.store(true);
  if (live_ != nullptr) live_->request_stop();
}

SessionResult Session::run(const std::function<void(const FrameWork&)>& on_pose) {
  if (ran_) throw std::logic_error("a session runs once");
  ran_ = true;
  use_engine_threads_only();
  SessionResult r;
  Outputs out;
  out.udp = udp_ ? &*udp_ : nullptr;
  out.dds = dds_ ? &*dds_ : nullptr;
  out.latency = latency_ ? &*latency_ : nullptr;
  out.regions = regions_ ? &*regions_ : nullptr;
  out.predictor = predictor_ ? &*predictor_ : nullptr;
  out.tap = tap_.get();
  for (const track::Profile* u : users_) {
    out.user_names.push_back(packet::user_name(u->user));
    r.located_by_user.emplace_back(u->user, 0);
  }
  const int64_t last_frame = expected_frames() - 1;  // replay numbers every frame: ids 0 .. n - 1
  out.on_pose = [&](const FrameWork& w) {
    const track::Pose& p = w.pose;
    bool located = p.located, valid = p.valid, tracking = p.mode == headtrack::Mode::kTrack;
    const auto count = [&](const track::Pose& t) {
      if (csv_) csv_->write(t);
      if (t.located && t.user >= 0 && static_cast<size_t>(t.user) < r.located_by_user.size())
        ++r.located_by_user[static_cast<size_t>(t.user)].second;
    };
    count(p);
    for (const track::Pose& more : w.more_poses) {  // several users at once: a row each
      count(more);
      located = located || more.located;
      valid = valid || more.valid;
      tracking = tracking || more.mode == headtrack::Mode::kTrack;
    }
    r.located += located;
    r.valid += valid;
    r.tracking += tracking;
    if (located && r.first_lock < 0) r.first_lock = p.frame_id;
    if (tap_) tap_->on_frame(w, p.frame_id == last_frame);
    if (on_pose) on_pose(w);
  };
  if (d_.serial) {
    static_cast<RunStats&>(r.run) = run_serial(*stoppable_, *rig_, *tracker_, out, d_.max_frames);
    r.runner = "serial runner";
  } else {
    r.run = run_graph(*stoppable_, *rig_, *tracker_, out, d_.graph, d_.max_frames);
    r.runner = fmt::format("flow graph, {} threads, {} frames in flight{}{}", r.run.threads, d_.graph.tokens,
                           d_.graph.run_mode == RunMode::live ? ", live" : "",
                           r.run.deferred ? ", recognition apart" : "");
  }
  if (tap_) tap_->on_end();
  if (csv_) csv_->finish();
  if (latency_) r.latency_lost = latency_->close().lost;
  if (udp_) {
    r.opentrack_sent = udp_->opentrack().sent();
    r.opentrack_failed = udp_->opentrack().failed();
    r.opentrack_refused = udp_->opentrack().refused();
    r.udp = fmt::format("udp: opentrack packet to {}: {}\n", udp_->opentrack().destination().to_string(),
                        udp_->opentrack().summary());
    if (const auto* h = udp_->headtrack()) {
      r.headtrack_sent = h->sent();
      r.headtrack_failed = h->failed();
      r.headtrack_refused = h->refused();
      r.udp += fmt::format("udp: headtrack packet to {}: {}\n", h->destination().to_string(), h->summary());
    }
  }
  if (dds_) {
    r.dds_poses_sent = dds_->poses_sent();
    r.dds_states_sent = dds_->states_sent();
    r.dds_failed = dds_->failed();
  }
  if (live_ != nullptr) r.capture = live_->stats();
  if (regions_) r.regions = regions_->stats();
  if (paced_ != nullptr) r.paced = paced_->stats();
  if (live_ != nullptr) live_->set_region_feedback(nullptr);
  return r;
}

}  // namespace headtrack::engine::flow
