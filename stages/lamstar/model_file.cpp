// The LAMSTAR model file (model.hpp): little-endian binary, a 64-bit FNV-1a checksum at the end.
//
//   "HTLAMSTR"  u32 version (1)
//   u32 face_w face_h window_w window_h max_neurons
//   f64 tolerance alpha alpha_min sigma c_max beta reach threshold    u64 seed
//   u32 strips, then per strip f32 u0 v0 u1 v1 (must be the strips of layout.hpp)
//   per module: u32 length used overflow, f32 weights[used * length], u32 wins[used],
//               f32 face_links[used + 1], f32 nonface_links[used + 1]
//   per module pair i < j: f32 face[used_i * used_j], f32 nonface[used_i * used_j]
//   u64 FNV-1a of every byte above
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>

#include "io/atomic_file.hpp"
#include "io/frame_source.hpp"
#include "lamstar/model.hpp"

namespace headtrack::lamstar {
namespace fs = std::filesystem;
namespace {

static_assert(std::endian::native == std::endian::little, "the model file is little-endian");

constexpr char kMagic[8] = {'H', 'T', 'L', 'A', 'M', 'S', 'T', 'R'};
constexpr uint32_t kVersion = 1;

uint64_t fnv1a(const char* p, size_t n) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(p[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}

class Writer {
 public:
  template <class T>
  void put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out_.append(b, sizeof(T));
  }
  template <class T>
  void put_all(const std::vector<T>& v) {
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void raw(const char* p, size_t n) { out_.append(p, n); }
  std::string& bytes() { return out_; }

 private:
  std::string out_;
};

// Reads what the structure needs from [0, end): running out is a truncated file.
class Reader {
 public:
  Reader(const std::string& bytes, size_t end, std::string q) : b_(bytes), end_(end), q_(std::move(q)) {}
  template <class T>
  T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  template <class T>
  void get_all(std::vector<T>& v, size_t n) {
    need(n * sizeof(T));
    v.resize(n);
    std::memcpy(v.data(), b_.data() + at_, n * sizeof(T));
    at_ += n * sizeof(T);
  }
  void skip(size_t n) {
    need(n);
    at_ += n;
  }
  size_t at() const { return at_; }
  [[noreturn]] void fail(const std::string& what) const { throw io::InputError(q_ + ": " + what); }

 private:
  void need(size_t n) const {
    if (n > end_ - at_)
      fail("truncated (" + std::to_string(b_.size()) + " bytes; the model it describes needs more)");
  }
  const std::string& b_;
  size_t end_;
  size_t at_ = 0;
  std::string q_;
};

bool finite_all(const std::vector<float>& v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

void save_model(const fs::path& file, const Model& model) {
  Writer w;
  w.raw(kMagic, sizeof kMagic);
  w.put(kVersion);
  const LamstarParams& p = model.params();
  for (int v : {model.face().width, model.face().height, p.window.width, p.window.height, p.max_neurons})
    w.put(static_cast<uint32_t>(v));
  for (double v : {p.tolerance, p.alpha, p.alpha_min, p.sigma, p.c_max, p.beta, p.reach, p.threshold})
    w.put(v);
  w.put(p.seed);
  w.put(static_cast<uint32_t>(face_strips().size()));
  for (const StripRect& s : face_strips()) {
    for (float v : {s.u0, s.v0, s.u1, s.v1}) w.put(v);
  }
  const Network& net = model.network();
  for (const Module& m : net.modules()) {
    w.put(static_cast<uint32_t>(m.length));
    w.put(static_cast<uint32_t>(m.used));
    w.put(m.overflow);
    w.put_all(m.weights);
    w.put_all(m.wins);
    w.put_all(m.links[kFace]);
    w.put_all(m.links[kNonFace]);
  }
  for (size_t i = 0; i < net.modules().size(); ++i) {
    for (size_t j = i + 1; j < net.modules().size(); ++j) {
      w.put_all(net.pair_links(i, j)[kFace]);
      w.put_all(net.pair_links(i, j)[kNonFace]);
    }
  }
  w.put(fnv1a(w.bytes().data(), w.bytes().size()));
  try {
    io::write_file_atomically(file, w.bytes());
  } catch (const std::exception& e) {
    throw io::InputError(std::string("cannot write the LAMSTAR model: ") + e.what());
  }
}

Model load_model(const fs::path& file) {
  const std::string q = "'" + file.string() + "'";
  if (!fs::exists(file)) throw io::InputError(q + ": missing (no LAMSTAR model)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw io::InputError(q + ": cannot be read");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw io::InputError(q + ": cannot be read");
  if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw io::InputError(q + ": not a LAMSTAR model (no HTLAMSTR header)");
  const size_t end = bytes.size() >= sizeof kMagic + 8 ? bytes.size() - 8 : sizeof kMagic;
  Reader r(bytes, end, q);
  r.skip(sizeof kMagic);
  const auto version = r.get<uint32_t>();
  if (version != kVersion)
    r.fail("LAMSTAR model version " + std::to_string(version) + ", this build reads " +
           std::to_string(kVersion));
  uint32_t u[5];
  for (uint32_t& v : u) v = r.get<uint32_t>();
  const cv::Size face(static_cast<int>(u[0]), static_cast<int>(u[1]));
  LamstarParams p;
  p.window = {static_cast<int>(u[2]), static_cast<int>(u[3])};
  p.max_neurons = static_cast<int>(u[4]);
  if (u[0] < 8 || u[1] < 8 || u[0] > 4096 || u[1] > 4096) r.fail("face window out of range");
  if (u[2] < 8 || u[3] < 8 || u[2] > kMaxWindow || u[3] > kMaxWindow) r.fail("internal window out of range");
  for (double* v :
       {&p.tolerance, &p.alpha, &p.alpha_min, &p.sigma, &p.c_max, &p.beta, &p.reach, &p.threshold}) {
    *v = r.get<double>();
    if (!std::isfinite(*v)) r.fail("a parameter is not a finite number");
  }
  p.seed = r.get<uint64_t>();
  const auto strips = r.get<uint32_t>();
  if (strips != face_strips().size())
    r.fail(std::to_string(strips) + " strips, this build's layout has " +
           std::to_string(face_strips().size()));
  for (const StripRect& s : face_strips()) {
    for (float want : {s.u0, s.v0, s.u1, s.v1}) {
      if (r.get<float>() != want) r.fail("strips other than this build's layout");
    }
  }
  std::optional<Model> model;
  try {
    model.emplace(face, p);
  } catch (const std::invalid_argument& e) {
    r.fail(std::string("bad parameters: ") + e.what());
  }
  Network& net = model->network();
  for (Module& m : net.modules()) {
    const auto length = r.get<uint32_t>(), used = r.get<uint32_t>();
    m.overflow = r.get<uint32_t>();
    if (length != m.length) r.fail("a module's length does not match the window's strips");
    if (used > static_cast<uint32_t>(p.max_neurons)) r.fail("a module has more neurons than max_neurons");
    m.used = used;
    r.get_all(m.weights, static_cast<size_t>(used) * length);
    r.get_all(m.wins, used);
    r.get_all(m.links[kFace], used + 1);
    r.get_all(m.links[kNonFace], used + 1);
    if (!finite_all(m.weights) || !finite_all(m.links[kFace]) || !finite_all(m.links[kNonFace]))
      r.fail("a weight or link is not a finite number");
  }
  for (size_t i = 0; i < net.modules().size(); ++i) {
    for (size_t j = i + 1; j < net.modules().size(); ++j) {
      const size_t n = net.modules()[i].used * net.modules()[j].used;
      auto& pl = net.pair_links(i, j);
      r.get_all(pl[kFace], n);
      r.get_all(pl[kNonFace], n);
      if (!finite_all(pl[kFace]) || !finite_all(pl[kNonFace])) r.fail("a link is not a finite number");
    }
  }
  if (r.at() != end) r.fail("trailing bytes after the model");
  uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + end, sizeof stored);
  if (stored != fnv1a(bytes.data(), end)) r.fail("checksum mismatch (the file is corrupt)");
  net.quantize();
  return std::move(*model);
}

}  // namespace headtrack::lamstar
