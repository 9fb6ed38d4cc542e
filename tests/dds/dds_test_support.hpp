// What the DDS tests share: Cyclone DDS on loopback only (cyclonedds-loopback.xml, a domain of this
// process's own), and a reader that keeps every sample (reliable, keep all) of a topic, typed or as the
// serialized bytes a ROS 2 node would get.
#pragma once

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "io/frame_source.hpp"
#include "sim/blob_face.hpp"
#include "sim/simulation.hpp"
#include "support/test_support.hpp"
#include "track/profile.hpp"
#include "track/rig.hpp"
#include "track/training.hpp"

namespace headtrack::test {

inline std::string quoted(const std::filesystem::path& p) {
  return "'" + p.string() + "'";
}

// Simulates recordings of the blob face under `root` (name, simulate's flags after the target and the
// noise) and trains user "blob" on the one named "train" into root/profiles.
inline void simulate_and_train(const std::filesystem::path& root,
                               const std::vector<std::pair<std::string, std::string>>& recordings) {
  const std::string face = sim::write_blob_face(root).string() + "@0,0,100,120";
  for (const auto& [name, args] : recordings) {
    const auto r = run_command(quoted(headtrack_binary()) + " simulate --out " + quoted(root / name) +
                               " --target image:" + face + " --noise 1.5 " + args);
    if (r.status != 0) throw std::runtime_error("simulate " + name + ": " + r.output);
  }
  auto train = io::open_source((root / "train").string());
  track::Rig rig = track::open_rig((root / "train").string(), train->size(), std::nullopt, std::nullopt);
  track::TrainOptions opt;
  opt.user = "blob";
  opt.left = track::parse_ellipse(sim::first_target_ellipse(root / "train"));
  track::save_profile(root / "profiles", track::train_user(*train, rig, opt));
}

// Sets CYCLONEDDS_URI (loopback) and ROS_DOMAIN_ID (from the pid: test programs running at the same
// time do not see each other) for this process and the commands it runs. Returns the domain.
inline uint32_t use_loopback_dds() {
  const uint32_t domain = 100 + static_cast<uint32_t>(::getpid()) % 120;
  ::setenv("CYCLONEDDS_URI", "file://" HEADTRACK_DDS_LOOPBACK_XML, 1);
  ::setenv("ROS_DOMAIN_ID", std::to_string(domain).c_str(), 1);
  return domain;
}

// Reliable, keep-all: what a test needs to see every sample.
inline dds_qos_t* every_sample_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  return q;
}

// A participant with readers; deleted with it.
class DdsTestParticipant {
 public:
  explicit DdsTestParticipant(uint32_t domain) : pp_(dds_create_participant(domain, nullptr, nullptr)) {
    if (pp_ < 0) throw std::runtime_error(std::string("dds_create_participant: ") + dds_strretcode(pp_));
  }
  ~DdsTestParticipant() { dds_delete(pp_); }
  DdsTestParticipant(const DdsTestParticipant&) = delete;
  DdsTestParticipant& operator=(const DdsTestParticipant&) = delete;

  // A reader keeping every sample: reliable (the default) or best effort, keep all.
  dds_entity_t reader(const dds_topic_descriptor_t& type, const std::string& topic, bool reliable = true) {
    const dds_entity_t t = dds_create_topic(pp_, &type, topic.c_str(), nullptr, nullptr);
    if (t < 0) throw std::runtime_error("dds_create_topic " + topic + ": " + dds_strretcode(t));
    dds_qos_t* q = every_sample_qos();
    if (!reliable) dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    const dds_entity_t r = dds_create_reader(pp_, t, q, nullptr);
    dds_delete_qos(q);
    if (r < 0) throw std::runtime_error("dds_create_reader " + topic + ": " + dds_strretcode(r));
    return r;
  }

 private:
  dds_entity_t pp_;
};

// Every sample the reader holds, copied out (T a generated type without pointers that outlive the
// loan: copy what you need in `copy`).
template <class T, class Out, class Copy>
std::vector<Out> take_all(dds_entity_t reader, Copy copy) {
  std::vector<Out> out;
  for (;;) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const dds_return_t n = dds_take(reader, samples, infos, 64, 64);
    if (n < 0) throw std::runtime_error(std::string("dds_take: ") + dds_strretcode(n));
    for (int i = 0; i < n; ++i)
      if (infos[i].valid_data) out.push_back(copy(*static_cast<const T*>(samples[i])));
    if (n > 0) dds_return_loan(reader, samples, n);
    if (n < 64) return out;
  }
}

// Every sample the reader holds as its serialized bytes (encapsulation header first), as a ROS 2 rmw
// gets them.
inline std::vector<std::vector<uint8_t>> take_all_serialized(dds_entity_t reader) {
  std::vector<std::vector<uint8_t>> out;
  for (;;) {
    ddsi_serdata* data[64] = {};
    dds_sample_info_t infos[64];
    const dds_return_t n = dds_takecdr(reader, data, 64, infos, DDS_ANY_STATE);
    if (n < 0) throw std::runtime_error(std::string("dds_takecdr: ") + dds_strretcode(n));
    for (int i = 0; i < n; ++i) {
      if (infos[i].valid_data) {
        std::vector<uint8_t> bytes(ddsi_serdata_size(data[i]));
        ddsi_serdata_to_ser(data[i], 0, bytes.size(), bytes.data());
        out.push_back(std::move(bytes));
      }
      ddsi_serdata_unref(data[i]);
    }
    if (n < 64) return out;
  }
}

// Little-endian CDR (XCDR1) read as ROS 2's deserializer does: alignment to the size of each primitive,
// counted from the end of the 4-byte encapsulation header.
class CdrReader {
 public:
  explicit CdrReader(const std::vector<uint8_t>& bytes) : b_(bytes) {
    if (b_.size() < 4) throw std::runtime_error("no encapsulation header");
  }
  uint16_t encapsulation() const { return static_cast<uint16_t>(b_[0] << 8 | b_[1]); }  // big-endian id
  uint16_t options() const { return static_cast<uint16_t>(b_[2] << 8 | b_[3]); }
  size_t position() const { return pos_; }
  size_t payload_size() const { return b_.size() - 4; }

  template <class T>
  T get() {
    align(sizeof(T));
    need(sizeof(T));
    T v{};
    uint8_t raw[sizeof(T)];
    for (size_t i = 0; i < sizeof(T); ++i) raw[i] = b_[4 + pos_ + i];  // little-endian host
    std::memcpy(&v, raw, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  std::string string() {
    const auto n = get<uint32_t>();  // length with the terminating NUL
    need(n);
    if (n == 0 || b_[4 + pos_ + n - 1] != 0) throw std::runtime_error("string without its NUL");
    std::string s(reinterpret_cast<const char*>(&b_[4 + pos_]), n - 1);
    pos_ += n;
    return s;
  }

 private:
  void align(size_t a) { pos_ = (pos_ + a - 1) / a * a; }
  void need(size_t n) const {
    if (4 + pos_ + n > b_.size()) throw std::runtime_error("sample too short");
  }
  const std::vector<uint8_t>& b_;
  size_t pos_ = 0;
};

}  // namespace headtrack::test
