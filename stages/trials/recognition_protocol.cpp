#include "trials/recognition_protocol.hpp"

#include <fmt/format.h>

#include <map>

#include "calib/stereo_calibration.hpp"
#include "io/frame_source.hpp"
#include "sim/rig.hpp"
#include "sim/sensor.hpp"
#include "track/training.hpp"

namespace headtrack::eval {

int ProtocolResult::false_positive_runs() const {
  int n = 0;
  for (const PersonRun& r : runs) n += r.false_positive();
  return n;
}

double ProtocolResult::error_percent() const {
  return runs.empty() ? 0.0 : 100.0 * false_positive_runs() / static_cast<double>(runs.size());
}

int ProtocolResult::frames() const {
  int n = 0;
  for (const PersonRun& r : runs) n += r.frames;
  return n;
}

int ProtocolResult::locks_right() const {
  int n = 0;
  for (const PersonRun& r : runs) n += r.right;
  return n;
}

sim::HardSceneRequest person_request(int person, int min_others, int max_others, double vga_share) {
  sim::HardSceneRequest req;
  req.identity = person;
  req.min_others = min_others;
  req.max_others = max_others;
  req.vga_share = vga_share;
  return req;
}

bool on_user(const sim::HardScene& scene, const track::Pose& pose) {
  const cv::Point2d truth = scene.truth[pose.side == Side::kRight ? 1 : 0];
  return pose.located && std::abs(pose.centre.x - truth.x) <= scene.window.width * scene.scale / 2 &&
         std::abs(pose.centre.y - truth.y) <= scene.window.height * scene.scale / 2;
}

SceneUser scene_user(const sim::HardScene& first, int banks, track::BankSplit split, uint64_t seed,
                     const kernels::Table& kernels) {
  SceneUser u;
  track::Profile& profile = u.profile;
  profile.user = "trial";
  profile.face = first.window;
  profile.training_frames =
      static_cast<int>(first.training[0].size() / sim::HardSceneMaker::vector_length(first.window));
  const int w = first.window.width, h = first.window.height;
  track::train_banks(profile, net::SomBank(w, h, first.training[0]), net::SomBank(w, h, first.training[1]),
                     banks, split, seed, kernels);
  sim::RigConfig rc;
  rc.size = first.image;
  u.q = calib::rectify(sim::Rig(rc).calibration()).Q.clone();
  u.background.left = first.empty[0].clone();
  u.background.right = first.empty[1].clone();
  u.background.frames = 1;
  return u;
}

ProtocolResult run_recognizer_protocol(const sim::FaceSets& sets, const std::filesystem::path& data,
                                       const std::vector<int>& people, const ProtocolOptions& options,
                                       const kernels::Table& kernels) {
  sim::HardSceneMaker maker(sets, data);
  ProtocolResult result;
  for (const int person : people) {
    const uint64_t seed = sim::mix_seed(options.seed, static_cast<uint64_t>(person));
    sim::HardSceneRequest req =
        person_request(person, options.min_others, options.max_others, options.vga_share);
    const sim::HardScene first = maker.make(seed, 0, req);
    const SceneUser user = scene_user(first, options.banks, options.bank_split, seed, kernels);
    const track::Profile& profile = user.profile;
    track::Tracker tracker(profile, options.tracker, user.q, first.image, user.background, kernels);
    track::CameraFrontEnd front(first.image, std::nullopt, std::nullopt);
    PersonRun run;
    run.identity = first.identity;
    run.set = first.set;
    run.window = first.window;
    run.banks = profile.bank_count();
    req.training = false;
    track::ImagePyramid left, right;
    for (int f = 0; f < options.frames; ++f) {
      const sim::HardScene s = f == 0 ? first : maker.make(seed, static_cast<uint64_t>(f), req);
      front.process(s.frame[0], left);
      front.process(s.frame[1], right);
      tracker.reset();  // recognizer only: every frame is recognized afresh
      const track::Pose pose = tracker.process(f, left, right);
      ++run.frames;
      if (!pose.located) continue;
      ++run.locks;
      if (on_user(s, pose)) {
        ++run.right;
        if (run.first_lock < 0) run.first_lock = f;
      } else {
        run.worst_wrong = run.wrong == 0 ? pose.confidence : std::min(run.worst_wrong, pose.confidence);
        ++run.wrong;
      }
    }
    result.runs.push_back(run);
  }
  return result;
}

std::string protocol_table(const ProtocolResult& result) {
  struct Row {
    int runs = 0, fp = 0, frames = 0, locks = 0, right = 0, wrong = 0;
  };
  std::map<std::string, Row> by_set;
  Row all;
  for (const PersonRun& r : result.runs) {
    for (Row* row : {&by_set[r.set], &all}) {
      ++row->runs;
      row->fp += r.false_positive();
      row->frames += r.frames;
      row->locks += r.locks;
      row->right += r.right;
      row->wrong += r.wrong;
    }
  }
  std::string t =
      "| people of | runs | runs with a false positive | error | frames | frames locked on the user | wrong "
      "locks |\n"
      "|---|---:|---:|---:|---:|---:|---:|\n";
  const auto line = [&](const std::string& name, const Row& r) {
    t += fmt::format("| {} | {} | {} | {:.1f} % | {} | {} ({:.1f} %) | {} |\n", name, r.runs, r.fp,
                     r.runs > 0 ? 100.0 * r.fp / r.runs : 0.0, r.frames, r.right,
                     r.frames > 0 ? 100.0 * r.right / r.frames : 0.0, r.wrong);
  };
  for (const auto& [k, r] : by_set) line(k, r);
  line("all", all);
  for (const PersonRun& r : result.runs) {
    if (!r.false_positive()) continue;
    t += fmt::format("\n- {} ({}x{}): {} wrong lock(s) in {} frames, the best at {:.2f} %", r.identity,
                     r.window.width, r.window.height, r.wrong, r.frames, r.worst_wrong);
  }
  if (result.false_positive_runs() > 0) t += "\n";
  return t;
}

}  // namespace headtrack::eval
