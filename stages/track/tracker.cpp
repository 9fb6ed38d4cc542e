#include "track/tracker.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "io/yaml_file.hpp"

namespace headtrack::track {
namespace fs = std::filesystem;

// --- Config file -----------------------------------------------------------------------------------

namespace {

struct Field {
  TrackerConfigField doc;
  double TrackerConfig::*d;
  int TrackerConfig::*i;
  bool TrackerConfig::*b;
};

using K = TrackerConfigField::Kind;
constexpr Field kFields[] = {
    {{"recognition_threshold", K::real, 0, 100, "%",
      "recognizer confidence at or under which a window is the user and the tracker locks on (0 % is a "
      "perfect match; thesis 5.2 (7))"},
     &TrackerConfig::recognition_threshold,
     nullptr,
     nullptr},
    {{"detection_threshold", K::real, 0, 100, "%",
      "detector confidence over which the track is lost and recognition starts again (thesis 5.2 (8))"},
     &TrackerConfig::detection_threshold,
     nullptr,
     nullptr},
    {{"background_test", K::boolean, 0, 1, "",
      "a window is a face only if it is closer to the recognizer than to the background snapshot at the "
      "same place (thesis 5.2 (6)); only when the profiles folder has a background snapshot"},
     nullptr,
     nullptr,
     &TrackerConfig::background_test},
    {{"background_search", K::boolean, 0, 1, "",
      "with the background test, the recognition scan drops the places the test refuses before it picks "
      "where to search to the pixel, so a background window that matches the recognizer better than the "
      "user cannot hide the user, but a face cut by the image border may then be locked beside its centre; "
      "false: only the scan's one answer per level is tested"},
     nullptr,
     nullptr,
     &TrackerConfig::background_search},
    {{"recognize_on_loss", K::boolean, 0, 1, "",
      "a frame that loses the track is recognized again at once instead of on the next frame"},
     nullptr,
     nullptr,
     &TrackerConfig::recognize_on_loss},
    {{"min_depth_mm", K::real, 50, 100000, "mm",
      "nearest head distance the stereo match searches (sets the largest disparity); below max_depth_mm"},
     &TrackerConfig::min_depth_mm,
     nullptr,
     nullptr},
    {{"max_depth_mm", K::real, 50, 100000, "mm",
      "farthest head distance the stereo match searches (sets the smallest disparity)"},
     &TrackerConfig::max_depth_mm,
     nullptr,
     nullptr},
    {{"disparity_margin", K::integer, 1, 256, "px",
      "while tracking, the stereo match searches this many pixels either side of the predicted disparity"},
     nullptr,
     &TrackerConfig::disparity_margin,
     nullptr},
    {{"window_front_end", K::boolean, 0, 1, "",
      "while tracking, shade, rectify and reduce only the part of each frame the tracker will read (the "
      "predicted search window and the stereo band); false: every frame in full. The same poses either way"},
     nullptr,
     nullptr,
     &TrackerConfig::window_front_end},
    {{"smoothing_window", K::integer, 1, smoothing::MedianFilter::kMaxWindow, "positions",
      "the output is the median of this many last 3D positions (thesis 5.2 (12): 4); 1 is no smoothing"},
     nullptr,
     &TrackerConfig::smoothing_window,
     nullptr},
    {{"identification_ratio", K::real, 0, 10, "",
      "with several users (track --user all or a list), a lock names the user whose recognizer confidence "
      "is lowest relative to that recognizer's confidence on the other users' faces, and only at or under "
      "this ratio: an untrained face is named nobody (measured on untrained faces, bench/RESULTS.md); one "
      "user locks at recognition_threshold alone"},
     &TrackerConfig::identification_ratio,
     nullptr,
     nullptr},
};

const std::array<TrackerConfigField, std::size(kFields)> kDocs = [] {
  std::array<TrackerConfigField, std::size(kFields)> d{};
  for (std::size_t i = 0; i < std::size(kFields); ++i) d[i] = kFields[i].doc;
  return d;
}();

const Field& field_of(const TrackerConfigField& doc) {
  for (const Field& f : kFields)
    if (std::strcmp(f.doc.name, doc.name) == 0) return f;
  throw std::logic_error(std::string("tracker config: no field ") + doc.name);
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// `text` as YAML comment lines of at most `width` columns.
std::string comment(const std::string& text, std::size_t width = 100) {
  std::string out, line = "#";
  std::size_t i = 0;
  while (i < text.size()) {
    const std::size_t j = std::min(text.find(' ', i), text.size());
    const std::string word = text.substr(i, j - i);
    if (line.size() > 1 && line.size() + 1 + word.size() > width) {
      out += line + "\n";
      line = "#";
    }
    line += " " + word;
    i = j + 1;
  }
  return out + line + "\n";
}

std::string value_text(const TrackerConfigField& f, double v) {
  if (f.kind == K::boolean) return v != 0 ? "true" : "false";
  return number(v);
}

}  // namespace

double TrackerConfigField::value(const TrackerConfig& c) const {
  const Field& f = field_of(*this);
  if (f.d) return c.*(f.d);
  if (f.i) return c.*(f.i);
  return (c.*(f.b)) ? 1 : 0;
}

std::span<const TrackerConfigField> tracker_config_fields() {
  return kDocs;
}

TrackerConfig load_tracker_config(const fs::path& file) {
  const std::string q = "'" + file.string() + "'";
  if (!fs::exists(file)) throw io::InputError(q + ": missing");
  // Strict: a key given twice, a fraction where an integer belongs, a flag other than 0/1/true/false
  // are errors (io/yaml_file.hpp).
  const io::YamlFile y(file, "tracker config");
  TrackerConfig c;
  std::set<std::string> known;
  for (const Field& f : kFields) known.insert(f.doc.name);
  const cv::FileNode& root = y.root();
  for (const auto& key : root.isMap() ? root.keys() : std::vector<std::string>{}) {
    if (!known.count(key)) throw io::InputError(q + ": unknown field '" + key + "'");
  }
  for (const Field& f : kFields) {
    if (!y.has(root, f.doc.name)) continue;
    if (f.d) c.*(f.d) = y.real(root, f.doc.name, f.doc.lo, f.doc.hi);
    if (f.i)
      c.*(f.i) = static_cast<int>(y.integer(root, f.doc.name, static_cast<int64_t>(std::ceil(f.doc.lo)),
                                            static_cast<int64_t>(std::floor(f.doc.hi))));
    if (f.b) c.*(f.b) = y.flag(root, f.doc.name);
  }
  if (c.min_depth_mm >= c.max_depth_mm) throw io::InputError(q + ": min_depth_mm must be below max_depth_mm");
  return c;
}

std::string tracker_config_yaml(const TrackerConfig& c) {
  const TrackerConfig defaults;
  std::string s =
      "# headtrack tracker config: headtrack track --config FILE. Every field is optional (a missing one\n"
      "# keeps its default); confidences are percent, 0 % a perfect match. Plain YAML: the %YAML:1.0 line\n"
      "# OpenCV writes is not needed.\n";
  for (const auto& f : kDocs) {
    std::string range = f.kind == K::boolean ? std::string("true or false")
                                             : number(f.lo) + " .. " + number(f.hi) +
                                                   (*f.unit != '\0' ? std::string(" ") + f.unit : "");
    if (f.kind == K::integer) range += ", whole";
    s += "\n" +
         comment(std::string(f.help) + ". Range " + range + "; default " + value_text(f, f.value(defaults)) +
                 ".") +
         f.name + ": " + value_text(f, f.value(c)) + "\n";
  }
  return s;
}

void save_tracker_config(const TrackerConfig& c, const fs::path& file) {
  io::write_file_atomically(file, tracker_config_yaml(c));
}

// --- Tracker -----------------------------------------------------------------------------------------

struct Tracker::SideState {
  const CameraNets* nets = nullptr;
  std::vector<std::unique_ptr<scan::RecognitionScan>> scans;       // per level
  std::vector<std::unique_ptr<scan::BackgroundTest>> backgrounds;  // per level, empty without snapshot
  std::unique_ptr<scan::WindowSearch> search;
};

// One recognizer bank of a user (profile.hpp, "Several recognizer banks"): its networks per side.
struct Tracker::Bank {
  std::array<double, 2> impostor{0, 0};  // left, right: the recognizer on the other users' faces
  std::unique_ptr<SideState> left = std::make_unique<SideState>(), right = std::make_unique<SideState>();
};

struct Tracker::User {
  const Profile* profile = nullptr;
  std::vector<Bank> banks;  // the profile's banks (one for a one-bank profile)
};

namespace {

std::vector<const Profile*> checked_users(std::vector<const Profile*> users) {
  if (users.empty()) throw std::invalid_argument("tracker: no user");
  for (const Profile* p : users) {
    if (p == nullptr) throw std::invalid_argument("tracker: a null profile");
    if (!p->rig.matches(users.front()->rig))
      throw io::InputError(
          fmt::format("the profiles of '{}' and '{}' were trained on different rigs ({}; {})",
                      users.front()->user, p->user, users.front()->rig.describe(), p->rig.describe()));
  }
  return users;
}

// The largest trained face of the users.
cv::Size largest_face(const std::vector<const Profile*>& users) {
  cv::Size m;
  for (const Profile* p : users) m = {std::max(m.width, p->face.width), std::max(m.height, p->face.height)};
  return m;
}

// A bank vector (the ellipse's pixels of a w x h window) back as the window, the outside filled with the
// vector's mean.
cv::Mat unpack(const net::SomBank& bank, size_t i) {
  const uint8_t* v = bank.vector(i);
  uint64_t sum = 0;
  for (size_t k = 0; k < bank.length(); ++k) sum += v[k];
  cv::Mat w(bank.height(), bank.width(), CV_8UC1,
            cv::Scalar(static_cast<double>(sum) / static_cast<double>(std::max<size_t>(1, bank.length()))));
  for (const kernels::Span& sp : bank.spans()) {
    std::memcpy(w.ptr<uint8_t>(sp.y) + sp.x, v, static_cast<size_t>(sp.len));
    v += sp.len;
  }
  return w;
}

// How well `bank` matches faces that are not its user's: the median recognizer confidence of its winner
// on the recognizer vectors of `others` (each resized to the bank's window), percent.
double bank_impostor_level(const net::SomBank& bank, const std::vector<const net::SomBank*>& others,
                           const kernels::Table& k) {
  std::vector<double> c;
  std::vector<uint8_t> packed(bank.length());
  cv::Mat sized;
  for (const net::SomBank* o : others) {
    for (size_t i = 0; i < o->count(); i += 2) {
      cv::resize(unpack(*o, i), sized, cv::Size(bank.width(), bank.height()), 0, 0, cv::INTER_LINEAR);
      k.gather(sized.data, static_cast<ptrdiff_t>(sized.step), bank.spans().data(), bank.spans().size(),
               packed.data());
      c.push_back(bank.confidence(bank.winner(packed.data(), k).sad));
    }
  }
  if (c.empty()) return 0;
  std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
  return c[c.size() / 2];
}

}  // namespace

Tracker::Tracker(const Profile& profile, const TrackerConfig& config, const cv::Mat& q, cv::Size image,
                 const std::optional<Background>& background, const kernels::Table& kernels)
    : Tracker(std::vector<const Profile*>{&profile}, config, q, image, background, kernels) {}

Tracker::Tracker(std::vector<const Profile*> users_in, const TrackerConfig& config, const cv::Mat& q,
                 cv::Size image, const std::optional<Background>& background, const kernels::Table& kernels)
    : config_(config),
      image_(image),
      kernels_(&kernels),
      matcher_(
          [&] {
            users_in = checked_users(std::move(users_in));
            const cv::Size face = largest_face(users_in);
            stereo::MatcherConfig m;
            // The largest face window: the trained face at the smallest level, scaled back to level 0.
            m.max_window_width = static_cast<int>(std::ceil(face.width * 1.2 * 1.2)) + 4;
            m.max_window_height = static_cast<int>(std::ceil(face.height * 1.2 * 1.2)) + 4;
            const stereo::Triangulator t(q);
            const double far = t.disparity_at_depth(config.max_depth_mm).value_or(0);
            const double near = t.disparity_at_depth(config.min_depth_mm).value_or(image.width - 1);
            // (Clamped before the cast: a far depth's disparity can exceed any int for a wild rig.)
            m.min_disparity = static_cast<int>(std::clamp(std::floor(far), 0.0, 1e9));
            // The search needs a range of at least 2 pixels inside the image: a depth range that lies
            // beyond what this rig sees (a focal length or baseline far from the profile's, a config
            // for another rig) is the input's fault, said in its terms.
            if (m.min_disparity + 2 > image.width - 1) {
              throw io::InputError(fmt::format(
                  "the tracker's depth range {:g}-{:g} mm is not in this rig's view: at {:g} mm the "
                  "disparity "
                  "is {:.0f} px, wider than the {} px image (check the calibration's focal length and "
                  "baseline, "
                  "or max_depth_mm in --config)",
                  config.min_depth_mm, config.max_depth_mm, config.max_depth_mm, far, image.width));
            }
            m.max_disparity = static_cast<int>(
                std::clamp(std::ceil(near), static_cast<double>(m.min_disparity + 2), image.width - 1.0));
            return m;
          }(),
          kernels),
      triangulator_(q),
      pyramid_(pyramid::PyramidConfig{image, 1.2, kLevels - 1}) {
  tracks_.emplace_back(config.smoothing_window);
  d_min_ = matcher_.config().min_disparity;
  d_max_ = matcher_.config().max_disparity;
  const pyramid::Pyramid& pyr = pyramid_;
  ImagePyramid bp;  // the background snapshot's levels, per side
  for (const Profile* profile : users_in) {
    users_.emplace_back();
    users_.back().profile = profile;
    users_.back().banks.resize(static_cast<size_t>(profile->bank_count()));
    const int u = static_cast<int>(users_.size()) - 1;
    for (int b = 0; b < profile->bank_count(); ++b) {
      units_.emplace_back(u, b);
      for (Side s : {Side::kLeft, Side::kRight}) {
        SideState& st = side(u, b, s);
        st.nets = &profile->nets(b, s == Side::kLeft);
        for (int l = 0; l < kLevels; ++l) {
          st.scans.push_back(std::make_unique<scan::RecognitionScan>(
              profile->face.width, profile->face.height, pyr.size(l), kernels));
        }
        st.search = std::make_unique<scan::WindowSearch>(profile->face.width, profile->face.height, kernels);
        // The background test does not depend on the bank: bank 0's decides for every bank; each bank
        // has its own for its scans (a frame's scans run at the same time, and a test has scratch buffers).
        if (background && config.background_test) {
          const cv::Mat& snap = s == Side::kLeft ? background->left : background->right;
          if (snap.size() != image)
            throw std::invalid_argument("tracker: background snapshot of another size");
          bp.level[0] = snap;
          std::array<cv::Mat, kLevels - 1> reduced;
          pyr.process(snap, std::span<cv::Mat>(reduced.data(), reduced.size()));
          for (int l = 1; l < kLevels; ++l) bp.level[l] = reduced[l - 1];
          for (int l = 0; l < kLevels; ++l) {
            st.backgrounds.push_back(std::make_unique<scan::BackgroundTest>(bp.level[l], profile->face.width,
                                                                            profile->face.height, kernels));
          }
        }
      }
    }
  }
  // The user database: each user's recognizer scored against the other users' faces (their recognizer
  // vectors), per camera. A bank that matches every face well (a "generic" face) then has a low level,
  // and a lock is judged by its confidence relative to it.
  if (users_.size() > 1) {
    for (const auto& [u, b] : units_) {
      for (Side s : {Side::kLeft, Side::kRight}) {
        std::vector<const net::SomBank*> others;
        for (const auto& [v, c] : units_)
          if (v != u) others.push_back(&side(v, c, s).nets->recognizer);
        users_[static_cast<size_t>(u)].banks[static_cast<size_t>(b)].impostor[s == Side::kLeft ? 0 : 1] =
            bank_impostor_level(side(u, b, s).nets->recognizer, others, kernels);
      }
    }
  }
}

double Tracker::impostor_level(int user, Side s, int bank) const {
  return users_.at(static_cast<size_t>(user))
      .banks.at(static_cast<size_t>(bank))
      .impostor[s == Side::kRight ? 1 : 0];
}

int Tracker::bank_count(int user) const {
  return static_cast<int>(users_.at(static_cast<size_t>(user)).banks.size());
}

Tracker::~Tracker() = default;

int Tracker::user_count() const {
  return static_cast<int>(users_.size());
}

const Profile& Tracker::user_profile(int user) const {
  return *users_.at(static_cast<size_t>(user)).profile;
}

Tracker::SideState& Tracker::side(int user, int bank, Side s) {
  Bank& b = users_[static_cast<size_t>(user)].banks[static_cast<size_t>(bank)];
  return s == Side::kRight ? *b.right : *b.left;
}

const Tracker::SideState& Tracker::side(int user, int bank, Side s) const {
  const Bank& b = users_[static_cast<size_t>(user)].banks[static_cast<size_t>(bank)];
  return s == Side::kRight ? *b.right : *b.left;
}

void Tracker::set_max_users(int n) {
  if (n < 1 || n > user_count())
    throw std::invalid_argument(fmt::format("tracker: {} users at once, with {} user{} loaded", n,
                                            user_count(), user_count() == 1 ? "" : "s"));
  if (n > 1 && recognizer_)
    throw std::invalid_argument("tracker: a recognizer of its own serves one user, not several at once");
  if (n > 1 && defer_)
    throw std::invalid_argument("tracker: recognition apart from the frames serves one track, not several");
  tracks_.clear();
  for (int i = 0; i < n; ++i) tracks_.emplace_back(config_.smoothing_window);
  user_seen_.assign(static_cast<size_t>(user_count()), {Side::kNone, cv::Point2d(-1, -1)});
}

void Tracker::set_task_runner(TaskRunner run) {
  run_ = std::move(run);
}

void Tracker::set_recognizer(std::unique_ptr<Recognizer> r) {
  if (r && users_.size() > 1)
    throw std::invalid_argument("tracker: a recognizer of its own serves one user, not a user database");
  recognizer_ = std::move(r);
}

void Tracker::recognize(const ImagePyramid& left, const ImagePyramid& right, std::vector<SideCandidate>& l,
                        std::vector<SideCandidate>& r, std::vector<int>& lb, std::vector<int>& rb,
                        const std::vector<char>* skip, const std::function<cv::Point2d(int, Side)>& hint,
                        const TaskRunner* run) {
  const int n = static_cast<int>(users_.size());
  l.assign(static_cast<size_t>(n), SideCandidate{});
  r.assign(static_cast<size_t>(n), SideCandidate{});
  lb.assign(static_cast<size_t>(n), 0);
  rb.assign(static_cast<size_t>(n), 0);
  left.require_all();  // window-only frames (a loss recognized in the same frame)
  right.require_all();
  static const TaskRunner in_order = [](int count, const std::function<void(int)>& task) {
    for (int i = 0; i < count; ++i) task(i);
  };
  const TaskRunner& runner = run != nullptr ? (*run ? *run : in_order) : (run_ ? run_ : in_order);
  if (recognizer_) {
    recognizer_->recognize(left, right, runner, l[0], r[0]);
    return;
  }
  scan::RecognitionParams params;
  params.threshold_percent = config_.recognition_threshold;
  const auto image = [&](int side, int level) -> const cv::Mat& {
    return (side == 0 ? left : right).level[static_cast<size_t>(level)];
  };
  // The (user, bank) units' scans of both sides at every level: with one bank a user, unit u is user u.
  const int units = static_cast<int>(units_.size());
  std::vector<scan::ScanResult> results(static_cast<size_t>(units) * 2 * kLevels);
  const auto task = [&](int i) {
    const auto [u, b] = units_[static_cast<size_t>(i / (2 * kLevels))];
    const int s = (i / kLevels) % 2, lv = i % kLevels;
    if (skip != nullptr && (*skip)[static_cast<size_t>(u)] != 0) return;
    const Profile& profile = *users_[static_cast<size_t>(u)].profile;
    const cv::Mat& img = image(s, lv);
    if (img.cols < profile.face.width || img.rows < profile.face.height) return;
    const Side sd = s == 0 ? Side::kLeft : Side::kRight;
    SideState& st = side(u, b, sd);
    scan::RecognitionParams p = params;
    if (!st.backgrounds.empty() && config_.background_search)
      p.background = st.backgrounds[static_cast<size_t>(lv)].get();
    if (hint) {
      const cv::Point2d seen = hint(u, sd);
      if (seen.x >= 0) {
        const cv::Point2d at = pyramid_.from_base(seen, lv);
        p.hint = {static_cast<int>(std::lround(at.x)), static_cast<int>(std::lround(at.y))};
      }
    } else if (tracks_.front().last_side == sd) {
      // Where the face was last seen, at this level: the scan descends from there too.
      const cv::Point2d at = pyramid_.from_base(tracks_.front().last_seen, lv);
      p.hint = {static_cast<int>(std::lround(at.x)), static_cast<int>(std::lround(at.y))};
    }
    results[static_cast<size_t>(i)] = st.scans[static_cast<size_t>(lv)]->scan(img, st.nets->recognizer, p);
  };
  runner(units * 2 * kLevels, task);
  // Each user's and side's best over its banks and levels (in bank, then level order; ties to the
  // lower bank and level): every bank of every side competes by SAD, as the two sides do.
  for (int unit = 0; unit < units; ++unit) {
    const auto [u, b] = units_[static_cast<size_t>(unit)];
    for (int s = 0; s < 2; ++s) {
      const Side sd = s == 0 ? Side::kLeft : Side::kRight;
      const SideState& bg = side(u, 0, sd);  // bank 0 holds the side's background tests
      SideCandidate& best = (s == 0 ? l : r)[static_cast<size_t>(u)];
      int& best_bank = (s == 0 ? lb : rb)[static_cast<size_t>(u)];
      for (int lv = 0; lv < kLevels; ++lv) {
        const scan::ScanResult& res =
            results[(static_cast<size_t>(unit) * 2 + static_cast<size_t>(s)) * kLevels +
                    static_cast<size_t>(lv)];
        best.evaluations += res.evaluations;
        if (!res.found || res.sad >= best.sad) continue;
        const cv::Mat& img = image(s, lv);
        if (!bg.backgrounds.empty() &&
            !bg.backgrounds[static_cast<size_t>(lv)]->is_face(img, res.position, res.sad)) {
          best.background_rejected = true;
          continue;
        }
        best.found = true;
        best.level = lv;
        best.position = res.position;
        best.sad = res.sad;
        best.confidence = res.confidence;
        best_bank = b;
      }
    }
  }
}

void Tracker::lose(Track& t) {
  t.mode = Mode::kRecognize;
  t.tracked = Side::kNone;
  t.level = -1;
  t.position.reset();
  t.disparity.reset();
  t.smoother.reset();
}

void Tracker::reset() {
  for (Track& t : tracks_) {
    lose(t);
    t.last_side = Side::kNone;
  }
  for (auto& seen : user_seen_) seen = {Side::kNone, cv::Point2d(-1, -1)};
}

bool Tracker::lock_on(Track& t, Pose& pose, int user, const SideCandidate& l, const SideCandidate& r,
                      int bank_l, int bank_r) {
  const Side s = arbitrate(l, r);
  if (s == Side::kNone) return false;
  const SideCandidate* chosen = s == Side::kLeft ? &l : &r;
  start_track(t, user, s == Side::kLeft ? bank_l : bank_r, s, chosen->level, chosen->position);
  pose.confidence = chosen->confidence;
  return true;
}

void Tracker::start_track(Track& t, int user, int bank, Side s, int level, cv::Point position) {
  t.mode = Mode::kTrack;
  t.user = user;
  t.bank = bank;
  t.tracked = s;
  t.level = level;
  t.position.reset();
  t.disparity.reset();
  t.smoother.reset();
  t.current = position;
  t.position.update(cv::Point2d(t.current));
}

void Tracker::finish_located(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right,
                             bool tracking) {
  pose.located = true;
  pose.user = t.user;
  pose.bank = t.bank;
  pose.side = t.tracked;
  pose.level = t.level;
  locate_3d(t, pose, left, right, tracking);
  t.last_side = t.tracked;
  t.last_seen = pose.centre;
}

bool Tracker::recognize_and_lock(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right,
                                 const std::vector<char>* skip,
                                 const std::function<cv::Point2d(int, Side)>& hint,
                                 const std::function<void(int, Side, SideCandidate&)>& filter) {
  std::vector<SideCandidate> l, r;
  std::vector<int> lb, rb;
  recognize(left, right, l, r, lb, rb, skip, hint);
  if (filter) {
    for (size_t u = 0; u < l.size(); ++u) {
      filter(static_cast<int>(u), Side::kLeft, l[u]);
      filter(static_cast<int>(u), Side::kRight, r[u]);
    }
  }
  for (size_t u = 0; u < l.size(); ++u) pose.evaluations += l[u].evaluations + r[u].evaluations;
  const int best = pick_user(l, r, lb, rb, skip, pose.identification);
  if (best < 0) return false;
  const auto at = static_cast<size_t>(best);
  return lock_on(t, pose, best, l[at], r[at], lb[at], rb[at]);
}

int Tracker::pick_user(const std::vector<SideCandidate>& l, const std::vector<SideCandidate>& r,
                       const std::vector<int>& lb, const std::vector<int>& rb, const std::vector<char>* skip,
                       double& identification) const {
  if (users_.size() == 1) return 0;
  // The user database: the user whose better side matches best, named only within the identification
  // threshold (an untrained face, however close to one user, is not that user).
  // Each user's confidence relative to how well their recognizer matches the other users' faces: a
  // user whose bank matches any face well does not win every lock.
  int best = -1;
  double best_ratio = 0;
  for (size_t u = 0; u < l.size(); ++u) {
    if (skip != nullptr && (*skip)[u] != 0) continue;
    const Side s = arbitrate(l[u], r[u]);
    if (s == Side::kNone) continue;
    const double level = impostor_level(static_cast<int>(u), s, (s == Side::kLeft ? lb : rb)[u]);
    const double ratio = (s == Side::kLeft ? l[u] : r[u]).confidence / std::max(level, 1e-6);
    if (best < 0 || ratio < best_ratio) {
      best = static_cast<int>(u);
      best_ratio = ratio;
    }
  }
  identification = best_ratio;
  if (best < 0 || best_ratio > config_.identification_ratio) return -1;
  return best;
}

Tracker::Hint Tracker::recognition_hint() const {
  const Track& t = tracks_.front();
  return {t.last_side, t.last_seen};
}

void Tracker::set_defer_recognition(bool on) {
  if (on && tracks_.size() > 1)
    throw std::invalid_argument("tracker: recognition apart from the frames serves one track, not several");
  defer_ = on;
}

Tracker::Lock Tracker::recognize_lock(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right,
                                      const Hint& hint, const TaskRunner& run) {
  Lock lock;
  lock.frame_id = frame_id;
  std::vector<SideCandidate> l, r;
  std::vector<int> lb, rb;
  // The hint of process(): every user descends from where the face was last seen, on that side.
  const auto from = [&](int, Side s) { return hint.side == s ? hint.seen : cv::Point2d(-1, -1); };
  recognize(left, right, l, r, lb, rb, nullptr, from, &run);
  for (size_t u = 0; u < l.size(); ++u) lock.evaluations += l[u].evaluations + r[u].evaluations;
  const int best = pick_user(l, r, lb, rb, nullptr, lock.identification);
  if (best < 0) return lock;
  const auto at = static_cast<size_t>(best);
  const Side s = arbitrate(l[at], r[at]);
  if (s == Side::kNone) return lock;
  const SideCandidate& chosen = s == Side::kLeft ? l[at] : r[at];
  lock.found = true;
  lock.user = best;
  lock.bank = s == Side::kLeft ? lb[at] : rb[at];
  lock.side = s;
  lock.level = chosen.level;
  lock.position = chosen.position;
  lock.confidence = chosen.confidence;
  return lock;
}

Pose Tracker::adopt(int64_t frame_id, const Lock& lock, const ImagePyramid& left, const ImagePyramid& right) {
  Track& t = tracks_.front();
  Pose pose;
  pose.frame_id = frame_id;
  last_frame_ = frame_id;
  if (!lock.found) {
    pose.mode = t.mode;
    return pose;
  }
  // lock_on's state, from the lock's frame; this frame is that frame's next one as far as the
  // prediction goes (one position: next() is the position itself).
  start_track(t, lock.user, lock.bank, lock.side, lock.level, lock.position);
  pose.mode = Mode::kTrack;
  if (track_step(t, pose, left, right)) finish_located(t, pose, left, right, true);
  return pose;
}

bool Tracker::track_step(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right) {
  SideState& st = side(t.user, t.bank, t.tracked);
  const cv::Mat& img = (t.tracked == Side::kLeft ? left : right).level[static_cast<size_t>(t.level)];
  const cv::Point2d p = t.position.next();
  const cv::Point predicted(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  (t.tracked == Side::kLeft ? left : right).require(t.level, st.search->read_area(predicted));
  const scan::SearchResult res = st.search->search(img, predicted, st.nets->detector, st.nets->tracker,
                                                   config_.detection_threshold, run_);
  pose.evaluations += res.detector_evaluations + res.tracker_evaluations;
  if (!res.found) {
    lose(t);
    return false;
  }
  t.current = res.position;
  t.position.update(cv::Point2d(t.current));
  pose.confidence = res.tracker_confidence;
  return true;
}

Pose Tracker::process(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right) {
  if (tracks_.size() > 1) {
    std::vector<Pose> poses;
    process_tracks(frame_id, left, right, poses);
    return poses.front();
  }
  Track& t = tracks_.front();
  Pose pose;
  pose.frame_id = frame_id;
  last_frame_ = frame_id;
  pose.mode = t.mode;
  if (t.mode == Mode::kRecognize) {
    if (defer_ || !recognize_and_lock(t, pose, left, right)) return pose;
  } else if (!track_step(t, pose, left, right)) {
    if (!config_.recognize_on_loss || defer_) return pose;
    // The face left the predicted window (a jump larger than w/2, or a fast move): recognize it in
    // this same frame rather than report it lost and wait for the next.
    pose.mode = Mode::kRecognize;
    if (!recognize_and_lock(t, pose, left, right)) return pose;
  }
  finish_located(t, pose, left, right, pose.mode == Mode::kTrack);
  return pose;
}

void Tracker::process(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right,
                      std::vector<Pose>& poses) {
  if (tracks_.size() > 1) {
    process_tracks(frame_id, left, right, poses);
    return;
  }
  poses.resize(1);
  poses.front() = process(frame_id, left, right);
}

// --- Several users at once -------------------------------------------------------------------------

namespace {

// The share of `a`'s area that `b` covers.
double covered(const cv::Rect& a, const cv::Rect& b) {
  if (a.area() <= 0) return 0;
  return static_cast<double>((a & b).area()) / static_cast<double>(a.area());
}

cv::Rect grown(const cv::Rect& r, double share) {
  const int dx = static_cast<int>(std::lround(r.width * share / 2)),
            dy = static_cast<int>(std::lround(r.height * share / 2));
  return {r.x - dx, r.y - dy, r.width + 2 * dx, r.height + 2 * dy};
}

}  // namespace

cv::Rect Tracker::left_window(const Track& t, const Pose& p) const {
  if (!p.located || p.window.width <= 0) return {};
  cv::Rect w(static_cast<int>(std::lround(p.centre.x - p.window.width / 2.0)),
             static_cast<int>(std::lround(p.centre.y - p.window.height / 2.0)), p.window.width,
             p.window.height);
  if (p.side == Side::kLeft) return w;
  double d = 0;
  if (p.valid)
    d = p.disparity;
  else if (t.disparity.has_value())
    d = t.disparity.next();
  else
    return {};
  w.x += static_cast<int>(std::lround(d));  // disparity = left x - right x
  return w;
}

double Tracker::own_ratio(const Track& t, const ImagePyramid& left, const ImagePyramid& right) const {
  const SideState& st = side(t.user, t.bank, t.tracked);
  const net::SomBank& bank = st.nets->recognizer;
  const ImagePyramid& pyr = t.tracked == Side::kLeft ? left : right;
  const cv::Mat& img = pyr.level[static_cast<size_t>(t.level)];
  const cv::Rect w(t.current.x - bank.width() / 2, t.current.y - bank.height() / 2, bank.width(),
                   bank.height());
  if ((w & cv::Rect(0, 0, img.cols, img.rows)) != w) return std::numeric_limits<double>::infinity();
  pyr.require(t.level, w);
  std::vector<uint8_t> packed(bank.length());
  kernels_->gather(img.ptr<uint8_t>(w.y) + w.x, static_cast<ptrdiff_t>(img.step), bank.spans().data(),
                   bank.spans().size(), packed.data());
  const double confidence = bank.confidence(bank.winner(packed.data(), *kernels_).sad);
  return confidence / std::max(impostor_level(t.user, t.tracked, t.bank), 1e-6);
}

void Tracker::process_tracks(int64_t frame_id, const ImagePyramid& left, const ImagePyramid& right,
                             std::vector<Pose>& poses) {
  last_frame_ = frame_id;
  const size_t n = tracks_.size();
  poses.assign(n, Pose{});
  const auto located = [&](size_t i) {
    Track& t = tracks_[i];
    Pose& pose = poses[i];
    pose.located = true;
    pose.user = t.user;
    pose.bank = t.bank;
    pose.side = t.tracked;
    pose.level = t.level;
  };
  // Every track's TRACK step, then its stereo.
  for (size_t i = 0; i < n; ++i) {
    Track& t = tracks_[i];
    poses[i].frame_id = frame_id;
    poses[i].mode = t.mode;
    if (t.mode != Mode::kTrack || !track_step(t, poses[i], left, right)) continue;
    located(i);
    locate_3d(t, poses[i], left, right, true);
  }
  // Two tracks on one face (a crossing): the better own recognizer keeps it, ties to the earlier track.
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      if (!poses[i].located || !poses[j].located) continue;
      const cv::Rect a = left_window(tracks_[i], poses[i]), b = left_window(tracks_[j], poses[j]);
      if (a.area() <= 0 || b.area() <= 0) continue;
      const double shared =
          static_cast<double>((a & b).area()) / static_cast<double>(std::min(a.area(), b.area()));
      if (shared <= 0.5) continue;
      const size_t loser = own_ratio(tracks_[j], left, right) < own_ratio(tracks_[i], left, right) ? i : j;
      lose(tracks_[loser]);
      Pose lost;
      lost.frame_id = frame_id;
      lost.mode = Mode::kTrack;
      lost.evaluations = poses[loser].evaluations;
      poses[loser] = lost;
    }
  }
  // The first free track (free since the last frame, or lost in this one with recognize_on_loss).
  size_t f = n;
  for (size_t i = 0; i < n && f == n; ++i)
    if (tracks_[i].mode != Mode::kTrack && (poses[i].mode == Mode::kRecognize || config_.recognize_on_loss))
      f = i;
  if (f < n) {
    // The users tracked are not recognized; their faces are masked out of the frames recognition reads.
    std::vector<char> skip(users_.size(), 0);
    std::array<std::vector<cv::Rect>, 2> masks;  // level 0, per side
    for (size_t i = 0; i < n; ++i) {
      const Track& t = tracks_[i];
      const Pose& p = poses[i];
      if (t.mode != Mode::kTrack || !p.located) continue;
      skip[static_cast<size_t>(t.user)] = 1;
      const cv::Rect own = grown(cv::Rect(static_cast<int>(std::lround(p.centre.x - p.window.width / 2.0)),
                                          static_cast<int>(std::lround(p.centre.y - p.window.height / 2.0)),
                                          p.window.width, p.window.height),
                                 0.2);
      const int mine = p.side == Side::kLeft ? 0 : 1;
      masks[static_cast<size_t>(mine)].push_back(own);
      // In the other image: at the disparity (left x - right x), else anywhere along the same rows the
      // depth range allows.
      const int sign = p.side == Side::kLeft ? -1 : 1;
      cv::Rect other = own;
      if (t.disparity.has_value()) {
        other.x += sign * static_cast<int>(std::lround(p.valid ? p.disparity : t.disparity.next()));
      } else {
        const int lo = sign < 0 ? own.x - d_max_ : own.x + d_min_;
        const int hi = sign < 0 ? own.x - d_min_ : own.x + d_max_;
        other = cv::Rect(lo, own.y, hi - lo + own.width, own.height);
      }
      masks[static_cast<size_t>(1 - mine)].push_back(other);
    }
    left.require_all();
    right.require_all();
    for (int s = 0; s < 2; ++s) {
      const ImagePyramid& in = s == 0 ? left : right;
      ImagePyramid& out = s == 0 ? masked_left_ : masked_right_;
      for (int lv = 0; lv < kLevels; ++lv) {
        const cv::Mat& src = in.level[static_cast<size_t>(lv)];
        cv::Mat& dst = out.level[static_cast<size_t>(lv)];
        src.copyTo(dst);
        const cv::Rect all(0, 0, dst.cols, dst.rows);
        for (const cv::Rect& m : masks[static_cast<size_t>(s)]) {
          const cv::Point2d tl = pyramid_.from_base(cv::Point2d(m.tl()), lv);
          const cv::Point2d br = pyramid_.from_base(cv::Point2d(m.br()), lv);
          const cv::Rect at =
              cv::Rect(cv::Point(static_cast<int>(std::floor(tl.x)), static_cast<int>(std::floor(tl.y))),
                       cv::Point(static_cast<int>(std::ceil(br.x)), static_cast<int>(std::ceil(br.y)))) &
              all;
          if (at.area() <= 0) continue;
          cv::Mat roi = dst(at);
          roi.setTo(cv::mean(src(at)));
        }
      }
    }
    const auto hint = [&](int u, Side s) {
      const auto& seen = user_seen_[static_cast<size_t>(u)];
      return seen.first == s ? seen.second : cv::Point2d(-1, -1);
    };
    // A candidate window still over a tracked one by more than a quarter is no candidate.
    const auto filter = [&](int u, Side s, SideCandidate& c) {
      if (!c.found) return;
      const cv::Size face = users_[static_cast<size_t>(u)].profile->face;
      const cv::Rect w = pyramid_.rect_to_base(
          cv::Rect(c.position.x - face.width / 2, c.position.y - face.height / 2, face.width, face.height),
          c.level);
      for (const cv::Rect& m : masks[s == Side::kLeft ? 0 : 1])
        if (covered(w, m) > 0.25) c.found = false;
    };
    Track& t = tracks_[f];
    Pose& pose = poses[f];
    if (pose.mode == Mode::kTrack) pose.mode = Mode::kRecognize;  // lost in this frame, recognized again
    if (recognize_and_lock(t, pose, masked_left_, masked_right_, &skip, hint, filter)) {
      located(f);
      locate_3d(t, pose, left, right, false);
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (!poses[i].located) continue;
    Track& t = tracks_[i];
    t.last_side = t.tracked;
    t.last_seen = poses[i].centre;
    user_seen_[static_cast<size_t>(t.user)] = {t.tracked, poses[i].centre};
  }
}

std::optional<Tracker::FramePlan> Tracker::plan(int64_t frame_id) const {
  if (!config_.window_front_end || last_frame_ < 0 || frame_id <= last_frame_) return std::nullopt;
  // A free track recognizes: every pixel.
  for (const Track& t : tracks_)
    if (t.mode != Mode::kTrack) return std::nullopt;
  FramePlan plan;
  for (const Track& t : tracks_) add_plan(t, frame_id, plan);
  return plan;
}

void Tracker::add_plan(const Track& t, int64_t frame_id, FramePlan& plan) const {
  // The prediction k frames on (k = 1: position.next(), where process() will search).
  const double k = static_cast<double>(frame_id - last_frame_);
  const cv::Point2d now(t.current);
  const cv::Point2d p = now + k * (t.position.next() - now);
  const cv::Point at(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  LevelAreas& mine = t.tracked == Side::kLeft ? plan.left : plan.right;
  LevelAreas& other = t.tracked == Side::kLeft ? plan.right : plan.left;
  const Bank& b = users_[static_cast<size_t>(t.user)].banks[static_cast<size_t>(t.bank)];
  const cv::Rect search = (t.tracked == Side::kRight ? b.right : b.left)->search->read_area(at);
  mine.level[static_cast<size_t>(t.level)] = unite(mine.level[static_cast<size_t>(t.level)], search);
  // Every face window the search can end on, at level 0 (stereo reads it and its neighbours).
  cv::Rect base = pyramid_.rect_to_base(search, t.level);
  base = cv::Rect(base.x - 2, base.y - 2, base.width + 4, base.height + 4);
  mine.level[0] = unite(mine.level[0], base);
  int lo = d_min_, hi = d_max_;
  if (t.disparity.has_value()) {
    // Disparity changes slowly: the next frame's prediction serves a frame or two on.
    const int c = static_cast<int>(std::lround(t.disparity.next()));
    lo = c - config_.disparity_margin;
    hi = c + config_.disparity_margin;
  }
  other.level[0] = unite(other.level[0], matcher_.read_area(t.tracked, base, lo, hi));
}

void Tracker::locate_3d(Track& t, Pose& pose, const ImagePyramid& left, const ImagePyramid& right,
                        bool tracking) {
  const pyramid::Pyramid& pyr = pyramid_;
  const cv::Point centre_l = t.current;
  const cv::Size face = users_[static_cast<size_t>(t.user)].profile->face;
  const cv::Rect window_l(centre_l.x - face.width / 2, centre_l.y - face.height / 2, face.width, face.height);
  const cv::Rect window = pyr.rect_to_base(window_l, t.level);
  const cv::Point2d centre = pyr.to_base(cv::Point2d(centre_l), t.level);
  pose.centre = centre;
  pose.window = window.size();
  const Side s = t.tracked == Side::kLeft ? Side::kLeft : Side::kRight;
  // What the match reads (window-only frames): the window and its neighbours, the other image's band.
  const ImagePyramid& mine = s == Side::kLeft ? left : right;
  const ImagePyramid& other = s == Side::kLeft ? right : left;
  mine.require(0, cv::Rect(window.x - 1, window.y - 1, window.width + 2, window.height + 2));
  const auto full_range = [&] {
    other.require(0, matcher_.read_area(s, window, d_min_, d_max_));
    return matcher_.match(left.level[0], right.level[0], s, window, d_min_, d_max_);
  };
  stereo::Match m;
  if (tracking && t.disparity.has_value()) {
    const int d = static_cast<int>(std::lround(t.disparity.next()));
    other.require(0,
                  matcher_.read_area(s, window, d - config_.disparity_margin, d + config_.disparity_margin));
    m = matcher_.match_around(left.level[0], right.level[0], s, window, t.disparity.next(),
                              config_.disparity_margin);
    if (m.reject == stereo::Reject::RangeEdge) m = full_range();
  } else {
    m = full_range();
  }
  pose.stereo = m.reject;
  if (!m.ok()) return;
  const double x_left = m.x_left + (centre.x - window.x);
  const auto p = triangulator_.triangulate(x_left, centre.y, m.disparity);
  if (!p) return;
  pose.valid = true;
  pose.disparity = m.disparity;
  pose.raw_mm = *p;
  pose.smoothed_mm = t.smoother.push(*p);
  t.disparity.update(m.disparity);
}

}  // namespace headtrack::track
