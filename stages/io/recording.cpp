#include "io/recording.hpp"

#include <fcntl.h>  // AT_FDCWD
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "io/image_file.hpp"

namespace headtrack::io {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMetaFile = "meta.yml";
constexpr const char* kTimestampsFile = "timestamps.csv";
constexpr const char* kTimestampsHeader = "frame_id,left_ns,right_ns";
constexpr const char* kFormatName = "headtrack-recording";
constexpr int kFormatVersion = 1;

std::string quoted(const fs::path& p) {
  return p.string();
}

// Reads a required number from meta.yml; FileStorage gives 0 for a missing key, so check the node.
double read_number(const cv::FileStorage& fs, const fs::path& file, const char* key) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) throw InputError(quoted(file) + ": missing '" + key + "'");
  if (!node.isInt() && !node.isReal()) throw InputError(quoted(file) + ": '" + key + "' is not a number");
  return node.real();
}

int64_t read_integer(const cv::FileStorage& fs, const fs::path& file, const char* key) {
  const double v = read_number(fs, file, key);
  if (v != std::floor(v)) throw InputError(quoted(file) + ": '" + key + "' is not a whole number");
  return static_cast<int64_t>(v);
}

std::string trim_cr(std::string line) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
  return line;
}

// Parses "a,b,c" of three integers; false on anything else.
bool parse_row(const std::string& line, FrameInfo& row) {
  const char* p = line.data();
  const char* end = line.data() + line.size();
  int64_t* fields[3] = {&row.frame_id, &row.left_timestamp_ns, &row.right_timestamp_ns};
  for (int i = 0; i < 3; ++i) {
    const auto [next, ec] = std::from_chars(p, end, *fields[i]);
    if (ec != std::errc() || next == p) return false;
    p = next;
    if (i < 2) {
      if (p == end || *p != ',') return false;
      ++p;
    }
  }
  return p == end;
}

std::vector<FrameInfo> read_timestamps(const fs::path& dir, int64_t frame_count) {
  const fs::path file = dir / kTimestampsFile;
  std::ifstream in(file);
  if (!in) throw InputError(quoted(file) + ": missing or unreadable");
  std::string line;
  if (!std::getline(in, line) || trim_cr(line) != kTimestampsHeader) {
    throw InputError(quoted(file) + ": first line must be '" + kTimestampsHeader + "'");
  }
  std::vector<FrameInfo> rows;
  rows.reserve(static_cast<size_t>(frame_count));
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    line = trim_cr(line);
    if (line.empty()) continue;
    FrameInfo row;
    if (!parse_row(line, row)) {
      throw InputError(quoted(file) + ": line " + std::to_string(line_no) +
                       ": expected frame_id,left_ns,right_ns, got '" + line.substr(0, 80) + "'");
    }
    rows.push_back(row);
  }
  if (static_cast<int64_t>(rows.size()) != frame_count) {
    throw InputError(quoted(file) + ": " + std::to_string(rows.size()) + " rows, but " +
                     quoted(dir / kMetaFile) + " says " + std::to_string(frame_count) + " frames");
  }
  return rows;
}

// True for "NNNNNN.png" naming a frame index below frame_count.
bool is_frame_of_recording(const std::string& name, int64_t frame_count) {
  if (name.size() != 10 || name.substr(6) != ".png") return false;
  int64_t index = -1;
  const auto [p, ec] = std::from_chars(name.data(), name.data() + 6, index);
  return ec == std::errc() && p == name.data() + 6 && index >= 0 && index < frame_count;
}

void check_frame_files(const fs::path& dir, const char* side, int64_t frame_count) {
  const fs::path folder = dir / side;
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw InputError(quoted(folder) + ": missing folder of " + side + " frames");
  for (int64_t i = 0; i < frame_count; ++i) {
    const fs::path file = folder / frame_file_name(i);
    if (!fs::is_regular_file(file, ec)) {
      throw InputError(quoted(file) + ": missing frame (" + quoted(dir / kMetaFile) + " says " +
                       std::to_string(frame_count) + " frames)");
    }
  }
  // A frame file beyond the count means meta.yml and the folder disagree; say so rather than
  // silently ignoring frames. Files that are not frames (notes, thumbnails) are left alone.
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() == ".png" && !is_frame_of_recording(name, frame_count)) {
      throw InputError(quoted(entry.path()) + ": unexpected frame file (" + quoted(dir / kMetaFile) +
                       " says " + std::to_string(frame_count) + " frames, named 000000.png to " +
                       (frame_count > 0 ? frame_file_name(frame_count - 1) : std::string("none")) + ")");
    }
  }
  if (ec) throw InputError(quoted(folder) + ": cannot list: " + ec.message());
}

// A folder that --force / overwrite may replace: a recording, or nothing at all.
void check_replaceable(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(quoted(dir) + " exists and is not a folder; not replacing it");
  if (!fs::exists(dir / kMetaFile, ec) && !fs::is_empty(dir, ec)) {
    throw InputError(quoted(dir) + " exists and is not a recording (no " + kMetaFile + "); not replacing it");
  }
}

// The folder name without a trailing separator, made absolute so parent_path() is the real parent.
fs::path normalized(const fs::path& dir) {
  fs::path p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

}  // namespace

std::string frame_file_name(int64_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.png", static_cast<long long>(index));
  return name;
}

RecordingMeta read_meta(const fs::path& dir) {
  const fs::path file = dir / kMetaFile;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(quoted(dir) + ": no such recording folder");
  if (!fs::is_regular_file(file, ec))
    throw InputError(quoted(file) + ": missing (is " + quoted(dir) + " a recording?)");
  cv::FileStorage fs;
  try {
    if (!fs.open(file.string(), cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML)) {
      throw InputError(quoted(file) + ": cannot open");
    }
  } catch (const cv::Exception& e) {
    throw InputError(quoted(file) + ": corrupt (not readable as YAML): " + e.msg);
  }
  RecordingMeta meta;
  try {
    const int64_t width = read_integer(fs, file, "width");
    const int64_t height = read_integer(fs, file, "height");
    if (width <= 0 || height <= 0 || width > 1 << 16 || height > 1 << 16) {
      throw InputError(quoted(file) + ": bad frame size " + std::to_string(width) + "x" +
                       std::to_string(height));
    }
    meta.size = cv::Size(static_cast<int>(width), static_cast<int>(height));
    meta.fps = read_number(fs, file, "fps");
    if (!(meta.fps > 0) || !std::isfinite(meta.fps))
      throw InputError(quoted(file) + ": 'fps' must be positive");
    meta.frame_count = read_integer(fs, file, "frame_count");
    if (meta.frame_count < 0) throw InputError(quoted(file) + ": 'frame_count' is negative");
    const cv::FileNode source = fs["source"];
    if (!source.empty() && !source.isNone()) {
      if (!source.isString()) throw InputError(quoted(file) + ": 'source' is not a string");
      meta.source = source.string();
    }
  } catch (const cv::Exception& e) {
    throw InputError(quoted(file) + ": corrupt: " + e.msg);
  }
  return meta;
}

// ---------------------------------------------------------------------------------------------------
// RecordingSource

RecordingSource::RecordingSource(fs::path dir) : dir_(std::move(dir)) {
  meta_ = read_meta(dir_);
  check_frame_files(dir_, "left", meta_.frame_count);
  check_frame_files(dir_, "right", meta_.frame_count);
  stamps_ = read_timestamps(dir_, meta_.frame_count);
}

RecordingSource::~RecordingSource() = default;

void RecordingSource::read_frame(const fs::path& file, cv::Mat& out) {
  detail::read_file_bytes(file, bytes_);
  detail::decode_image(file, bytes_, decoded_);
  if (decoded_.type() != CV_8UC1) {
    throw InputError(quoted(file) + ": not an 8-bit grayscale image (" + std::to_string(decoded_.channels()) +
                     " channels, " + std::to_string(8 * decoded_.elemSize1()) + " bits)");
  }
  if (decoded_.size() != meta_.size) {
    throw InputError(quoted(file) + ": frame is " + detail::size_text(decoded_.size()) + ", but " +
                     quoted(dir_ / kMetaFile) + " says " + detail::size_text(meta_.size));
  }
  decoded_.copyTo(out);  // in place when `out` already is CV_8UC1 of this size (a pooled buffer)
}

bool RecordingSource::read(cv::Mat& left, cv::Mat& right, FrameInfo& info) {
  if (next_ >= meta_.frame_count) return false;
  const std::string name = frame_file_name(next_);
  read_frame(dir_ / "left" / name, left);
  read_frame(dir_ / "right" / name, right);
  info = stamps_[static_cast<size_t>(next_)];
  ++next_;
  return true;
}

// ---------------------------------------------------------------------------------------------------
// RecordingWriter

struct RecordingWriter::Impl {
  fs::path dir;      // where the recording ends up
  fs::path staging;  // where it is written until finish()
  cv::Size size;
  double fps = 0;
  std::string source;
  bool overwrite = false;
  bool finished = false;
  std::vector<FrameInfo> rows;
  std::vector<unsigned char> encoded;  // reused PNG buffer
  std::vector<int> png_params{cv::IMWRITE_PNG_COMPRESSION, 1};

  void write_frame(const cv::Mat& image, const char* side, const std::string& name) {
    if (!cv::imencode(".png", image, encoded, png_params)) {
      throw InputError(quoted(staging / side / name) + ": cannot encode PNG");
    }
    detail::write_file_bytes(staging / side / name, encoded);
  }

  void write_timestamps() const {
    const fs::path file = staging / kTimestampsFile;
    std::ostringstream out;
    out << kTimestampsHeader << '\n';
    for (const FrameInfo& r : rows)
      out << r.frame_id << ',' << r.left_timestamp_ns << ',' << r.right_timestamp_ns << '\n';
    const std::string text = out.str();
    detail::write_file_bytes(file, std::vector<unsigned char>(text.begin(), text.end()));
  }

  void write_meta() const {
    const fs::path file = staging / kMetaFile;
    cv::FileStorage fs;
    try {
      if (!fs.open(file.string(), cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML)) {
        throw InputError(quoted(file) + ": cannot write");
      }
      fs << "format" << kFormatName;
      fs << "version" << kFormatVersion;
      fs << "width" << size.width;
      fs << "height" << size.height;
      fs << "fps" << fps;
      fs << "frame_count" << static_cast<int>(rows.size());
      fs << "source" << source;
      fs.release();
    } catch (const cv::Exception& e) {
      throw InputError(quoted(file) + ": cannot write: " + e.msg);
    }
  }

  // Moves the staging folder to `dir`: atomically where the file system allows (renameat2), so
  // there is never a moment with a half recording, and an old recording is replaced in one step.
  void move_into_place() {
    std::error_code ec;
    const bool exists = fs::exists(fs::symlink_status(dir, ec));
    if (!exists) {
      if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_NOREPLACE) == 0) return;
      if (errno == EEXIST)
        throw InputError(quoted(dir) + " appeared while the recording was written; not replacing it");
      if (errno != EINVAL && errno != ENOSYS) {
        throw InputError("cannot move " + quoted(staging) + " to " + quoted(dir) + ": " +
                         std::strerror(errno));
      }
      fs::rename(staging, dir, ec);
      if (ec) throw InputError("cannot move " + quoted(staging) + " to " + quoted(dir) + ": " + ec.message());
      return;
    }
    if (!overwrite) throw InputError(quoted(dir) + " already exists");
    check_replaceable(dir);
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) == 0) {
      fs::remove_all(staging, ec);  // the old recording, now under the staging name
      return;
    }
    if (errno != EINVAL && errno != ENOSYS) {
      throw InputError("cannot replace " + quoted(dir) + " with " + quoted(staging) + ": " +
                       std::strerror(errno));
    }
    // No atomic exchange on this file system: move the old one aside, move the new one in, and put
    // the old one back if that fails.
    const fs::path aside = fs::path(staging).concat(".old");
    fs::rename(dir, aside, ec);
    if (ec) throw InputError("cannot replace " + quoted(dir) + ": " + ec.message());
    fs::rename(staging, dir, ec);
    if (ec) {
      std::error_code ignored;
      fs::rename(aside, dir, ignored);
      throw InputError("cannot replace " + quoted(dir) + ": " + ec.message());
    }
    fs::remove_all(aside, ec);
  }
};

RecordingWriter::RecordingWriter(fs::path dir, cv::Size size, double fps, std::string source, bool overwrite)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.dir = normalized(dir);
  m.size = size;
  m.fps = fps;
  m.source = std::move(source);
  m.overwrite = overwrite;
  if (size.width <= 0 || size.height <= 0) {
    throw std::invalid_argument("RecordingWriter: bad frame size " + detail::size_text(size));
  }
  if (!(fps > 0) || !std::isfinite(fps))
    throw InputError("cannot record " + quoted(m.dir) + ": frame rate must be positive");
  const fs::path parent = m.dir.parent_path();
  std::error_code ec;
  if (!fs::is_directory(parent, ec)) {
    throw InputError("cannot write " + quoted(m.dir) + ": folder " + quoted(parent) + " does not exist");
  }
  if (fs::exists(fs::symlink_status(m.dir, ec))) {
    if (!overwrite) throw InputError(quoted(m.dir) + " already exists");
    check_replaceable(m.dir);
  }
  // A hidden sibling, so the final rename stays on one file system and is atomic.
  static std::atomic<int> counter{0};
  for (int attempt = 0;; ++attempt) {
    m.staging = parent / ("." + m.dir.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                          std::to_string(counter++));
    if (fs::create_directory(m.staging, ec)) break;
    if (ec || attempt > 100) {
      throw InputError("cannot create " + quoted(m.staging) + ": " +
                       (ec ? ec.message() : std::string("exists")));
    }
  }
  if (!fs::create_directory(m.staging / "left", ec) || !fs::create_directory(m.staging / "right", ec)) {
    fs::remove_all(m.staging, ec);
    throw InputError("cannot create folders in " + quoted(m.staging));
  }
}

RecordingWriter::~RecordingWriter() {
  if (impl_ && !impl_->finished) {
    std::error_code ec;
    fs::remove_all(impl_->staging, ec);
  }
}

void RecordingWriter::write(const cv::Mat& left, const cv::Mat& right, const FrameInfo& info) {
  Impl& m = *impl_;
  if (m.finished) throw std::logic_error("RecordingWriter::write after finish()");
  for (const cv::Mat* image : {&left, &right}) {
    if (image->type() != CV_8UC1 || image->size() != m.size) {
      throw std::invalid_argument("RecordingWriter: " + std::string(image == &left ? "left" : "right") +
                                  " frame must be CV_8UC1 of " + detail::size_text(m.size) + ", got " +
                                  detail::size_text(image->size()) + " of type " +
                                  std::to_string(image->type()));
    }
  }
  const std::string name = frame_file_name(static_cast<int64_t>(m.rows.size()));
  m.write_frame(left, "left", name);
  m.write_frame(right, "right", name);
  m.rows.push_back(info);
}

const fs::path& RecordingWriter::staging_dir() const {
  return impl_->staging;
}

int64_t RecordingWriter::frame_count() const {
  return static_cast<int64_t>(impl_->rows.size());
}

void RecordingWriter::finish() {
  Impl& m = *impl_;
  if (m.finished) throw std::logic_error("RecordingWriter::finish called twice");
  m.write_timestamps();
  m.write_meta();
  m.move_into_place();
  m.finished = true;
}

}  // namespace headtrack::io
