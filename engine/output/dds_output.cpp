#include "engine/output/dds_output.hpp"

#include <dds/dds.h>
#include <fmt/format.h>

#include <array>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "headtrack_dds.h"

namespace headtrack::engine::output {

namespace {

constexpr double kMetresPerMm = 1e-3;

std::string dds_error(std::string_view what, dds_return_t rc) {
  return fmt::format("DDS: {}: {} (check CYCLONEDDS_URI and the network interfaces)", what,
                     dds_strretcode(rc));
}

dds_entity_t check(dds_entity_t e, std::string_view what) {
  if (e < 0) throw DdsError(dds_error(what, e));
  return e;
}

// Best effort, keep last `depth` (ROS 2's sensor-data QoS), or reliable, keep all.
dds_qos_t* make_qos(DdsReliability reliability, int depth) {
  dds_qos_t* q = dds_create_qos();
  if (reliability == DdsReliability::reliable) {
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  } else {
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  }
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}

builtin_interfaces_msg_dds__Time_ ros_time(int64_t ns) {
  // builtin_interfaces/Time: seconds and nanoseconds [0, 1e9), floor division for stamps before 0.
  int64_t sec = ns / 1'000'000'000;
  int64_t nsec = ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    --sec;
  }
  return {static_cast<int32_t>(sec), static_cast<uint32_t>(nsec)};
}

int64_t from_ros_time(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<int64_t>(t.sec) * 1'000'000'000 + static_cast<int64_t>(t.nanosec);
}

geometry_msgs_msg_dds__Point_ point(const Vec3& v) {
  return {v.x, v.y, v.z};
}
Vec3 metres(const Vec3& mm) {
  return {mm.x * kMetresPerMm, mm.y * kMetresPerMm, mm.z * kMetresPerMm};
}
Vec3 vec3(const geometry_msgs_msg_dds__Point_& p) {
  return {p.x, p.y, p.z};
}

}  // namespace

// The participant and the entities below it; deleting the participant deletes them all.
class DdsParticipant {
 public:
  explicit DdsParticipant(std::optional<uint32_t> domain) {
    const uint32_t id = domain ? *domain : ros_domain_id();
    participant = check(dds_create_participant(id, nullptr, nullptr),
                        fmt::format("cannot create a participant in domain {}", id));
  }
  ~DdsParticipant() { dds_delete(participant); }
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  dds_entity_t topic(const dds_topic_descriptor_t& type, const std::string& name) {
    return check(dds_create_topic(participant, &type, name.c_str(), nullptr, nullptr),
                 "cannot create topic " + name);
  }

  dds_entity_t participant = 0;
  dds_entity_t pose_writer = 0, state_writer = 0;
  std::vector<dds_entity_t> readers;
  dds_entity_t waitset = 0;
};

std::string dds_topic_name(std::string_view ros_topic) {
  std::string_view t = ros_topic;
  if (!t.empty() && t.front() == '/') t.remove_prefix(1);
  auto bad = [&](std::string_view why) {
    return std::invalid_argument(fmt::format("'{}' is not a ROS 2 topic name: {}", ros_topic, why));
  };
  if (t.empty()) throw bad("it is empty");
  if (t.back() == '/') throw bad("it ends with '/'");
  bool token_start = true;
  for (const char c : t) {
    if (c == '/') {
      if (token_start) throw bad("it has an empty part ('//')");
      token_start = true;
      continue;
    }
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_')
      throw bad(fmt::format("'{}' is not a letter, digit, '_' or '/'", c));
    if (token_start && std::isdigit(static_cast<unsigned char>(c)) != 0)
      throw bad("a part starts with a digit");
    token_start = false;
  }
  return "rt/" + std::string(t);
}

std::string dds_state_topic_name(std::string_view ros_topic) {
  return dds_topic_name(ros_topic) + "/state";
}

uint32_t ros_domain_id() {
  const char* env = std::getenv("ROS_DOMAIN_ID");
  if (env == nullptr || *env == '\0') return 0;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (*end != '\0' || v < 0 || v > 232)
    throw std::invalid_argument(fmt::format("ROS_DOMAIN_ID '{}' is not a domain id (0 to 232)", env));
  return static_cast<uint32_t>(v);
}

DdsPoseOutput::DdsPoseOutput(const DdsOutputConfig& config) : config_(config) {
  if (config_.depth < 1) throw std::invalid_argument("DDS keep-last depth must be at least 1");
  const std::string pose_topic = dds_topic_name(config_.topic);
  const std::string state_topic = dds_state_topic_name(config_.topic);
  dds_ = std::make_unique<DdsParticipant>(config_.domain);
  dds_qos_t* q = make_qos(config_.reliability, config_.depth);
  const dds_entity_t pose = dds_->topic(geometry_msgs_msg_dds__PoseStamped__desc, pose_topic);
  const dds_entity_t state = dds_->topic(headtrack_msgs_msg_dds__TrackState__desc, state_topic);
  dds_->pose_writer = dds_create_writer(dds_->participant, pose, q, nullptr);
  dds_->state_writer = dds_create_writer(dds_->participant, state, q, nullptr);
  dds_delete_qos(q);
  check(dds_->pose_writer, "cannot create a writer on " + pose_topic);
  check(dds_->state_writer, "cannot create a writer on " + state_topic);
  if (config_.wait_for_readers > 0) wait_for_readers(pose_topic, state_topic);
}

void DdsPoseOutput::wait_for_readers(const std::string& pose_topic, const std::string& state_topic) {
  const auto need = static_cast<uint32_t>(config_.wait_for_readers);
  const dds_time_t deadline = dds_time() + static_cast<dds_duration_t>(config_.wait_seconds * 1e9);
  dds_publication_matched_status_t pose{}, state{};
  for (;;) {
    dds_get_publication_matched_status(dds_->pose_writer, &pose);
    dds_get_publication_matched_status(dds_->state_writer, &state);
    if (pose.current_count + state.current_count >= need) return;
    if (dds_time() > deadline)
      throw DdsError(fmt::format(
          "DDS: {} reader(s) on {} and {} on {} after {:g} s, not the {} asked for (both counted together)",
          pose.current_count, pose_topic, state.current_count, state_topic, config_.wait_seconds, need));
    dds_sleepfor(DDS_MSECS(5));
  }
}

DdsPoseOutput::~DdsPoseOutput() = default;

void DdsPoseOutput::publish(const HeadtrackPacket& p, float edge_distance) noexcept {
  const builtin_interfaces_msg_dds__Time_ stamp = ros_time(p.camera_ns);
  // The C API's char* fields: dds_write only reads them.
  char* frame = const_cast<char*>(config_.frame_id.c_str());
  const Vec3 position = metres(p.smoothed_mm);
  headtrack_msgs_msg_dds__TrackState_ st{};
  st.header.stamp = stamp;
  st.header.frame_id = frame;
  st.frame_id = p.frame_id;
  st.mode = static_cast<uint8_t>(p.mode);
  st.side = static_cast<uint8_t>(p.side);
  st.valid = p.valid;
  st.confidence = p.confidence;
  // The user database (track --user all): the user the packet names, else the configured one.
  std::array<char, packet::kUserNameSize + 1> named{};
  if (p.user >= 0 && p.user_name[0] != '\0') {
    std::memcpy(named.data(), p.user_name.data(), packet::kUserNameSize);
    st.user = named.data();
  } else {
    st.user = const_cast<char*>(config_.user.c_str());
  }
  st.position = point(position);
  st.raw_position = point(metres(p.raw_mm));
  st.edge_distance = edge_distance;
  if (dds_write(dds_->state_writer, &st) < 0)
    ++failed_;
  else
    ++states_;
  if (!p.valid) return;
  geometry_msgs_msg_dds__PoseStamped_ ps{};
  ps.header.stamp = stamp;
  ps.header.frame_id = frame;
  ps.pose.position = point(position);
  ps.pose.orientation = {0, 0, 0, 1};
  if (dds_write(dds_->pose_writer, &ps) < 0)
    ++failed_;
  else
    ++poses_;
}

DdsStateReader::DdsStateReader(const std::vector<std::string>& ros_topics, DdsReliability reliability,
                               std::optional<uint32_t> domain) {
  std::vector<std::string> names;
  names.reserve(ros_topics.size());
  for (const auto& t : ros_topics) names.push_back(dds_state_topic_name(t));
  dds_ = std::make_unique<DdsParticipant>(domain);
  dds_->waitset = check(dds_create_waitset(dds_->participant), "cannot create a wait set");
  // The reader keeps what arrives until it is taken (fuse takes every wake-up).
  dds_qos_t* q = make_qos(reliability, 256);
  for (size_t i = 0; i < names.size(); ++i) {
    const dds_entity_t topic = dds_->topic(headtrack_msgs_msg_dds__TrackState__desc, names[i]);
    const dds_entity_t reader = dds_create_reader(dds_->participant, topic, q, nullptr);
    if (reader < 0) {
      dds_delete_qos(q);
      check(reader, "cannot create a reader on " + names[i]);
    }
    dds_->readers.push_back(reader);
    dds_set_status_mask(reader, DDS_DATA_AVAILABLE_STATUS);
    check(dds_waitset_attach(dds_->waitset, reader, static_cast<dds_attach_t>(i)),
          "cannot wait on " + names[i]);
  }
  dds_delete_qos(q);
}

DdsStateReader::~DdsStateReader() = default;

int DdsStateReader::wait(int64_t timeout_ns, const std::function<void(size_t topic, const TrackState&)>& on) {
  std::vector<dds_attach_t> triggered(dds_->readers.size());
  const dds_return_t n = dds_waitset_wait(dds_->waitset, triggered.data(), triggered.size(), timeout_ns);
  if (n < 0) throw DdsError(dds_error("waiting for samples", n));
  int taken = 0;
  constexpr int kBatch = 32;
  void* samples[kBatch] = {};
  dds_sample_info_t infos[kBatch];
  // Every reader, not only the triggered ones: a sample that came in meanwhile is not left behind.
  for (size_t r = 0; r < dds_->readers.size(); ++r) {
    for (;;) {
      const dds_return_t got = dds_take(dds_->readers[r], samples, infos, kBatch, kBatch);
      if (got < 0) throw DdsError(dds_error("taking samples", got));
      for (int i = 0; i < got; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* m = static_cast<const headtrack_msgs_msg_dds__TrackState_*>(samples[i]);
        TrackState s;
        s.camera_ns = from_ros_time(m->header.stamp);
        s.frame_id = m->header.frame_id != nullptr ? m->header.frame_id : "";
        s.frame_id_number = m->frame_id;
        s.mode = static_cast<Mode>(m->mode);
        s.side = static_cast<Side>(m->side);
        s.valid = m->valid;
        s.confidence = m->confidence;
        s.user = m->user != nullptr ? m->user : "";
        s.position_m = vec3(m->position);
        s.raw_position_m = vec3(m->raw_position);
        s.edge_distance = m->edge_distance;
        on(r, s);
        ++taken;
      }
      if (got > 0) dds_return_loan(dds_->readers[r], samples, got);
      samples[0] = nullptr;  // the next take lends its own buffers
      if (got < kBatch) break;
    }
  }
  return taken;
}

std::vector<uint32_t> DdsStateReader::matched_writers() const {
  std::vector<uint32_t> out;
  for (const dds_entity_t r : dds_->readers) {
    dds_subscription_matched_status_t st{};
    dds_get_subscription_matched_status(r, &st);
    out.push_back(st.current_count);
  }
  return out;
}

}  // namespace headtrack::engine::output
