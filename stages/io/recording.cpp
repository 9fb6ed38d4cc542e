#include "io/recording.hpp"

#include <unistd.h>

#include <algorithm>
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

#include "io/atomic_file.hpp"
#include "io/image_file.hpp"
#include "io/limits.hpp"
#include "io/strict_number.hpp"
#include "io/text_input.hpp"
#include "io/yaml_file.hpp"

namespace headtrack::io {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMetaFile = "meta.yml";
constexpr const char* kTimestampsFile = "timestamps.csv";
constexpr const char* kTimestampsHeader = "frame_id,left_ns,right_ns";
constexpr const char* kFormatName = "headtrack-recording";
// Version 1: PNG frames (no frame_format field). Version 2: frame_format names how the frames are stored.
constexpr int kFormatVersionPng = 1;
constexpr int kFormatVersion = 2;

std::string quoted(const fs::path& p) {
  return p.string();
}

std::vector<FrameInfo> read_timestamps(const fs::path& dir, int64_t frame_count) {
  const fs::path file = dir / kTimestampsFile;
  TextLines in(file, "timestamps file");
  std::string line;
  if (!in.next(line) || line != kTimestampsHeader) {
    throw InputError(quoted(file) + ": first line must be '" + kTimestampsHeader + "'");
  }
  // Frame ids increase from row to row (a live capture's may have gaps) and each camera's times never go
  // back: a recording is one pass through time, and the poses of a run are matched to the truth by
  // frame id, so a permuted or repeated id would pair poses with the wrong frames.
  std::vector<FrameInfo> rows;
  while (in.next(line)) {
    if (line.empty()) continue;
    const auto fields = split_fields(line, ',');
    FrameInfo row;
    int64_t values[3] = {0, 0, 0};
    bool ok = fields.size() == 3;
    for (size_t i = 0; ok && i < 3; ++i) {
      const auto v = parse_integer(fields[i]);
      ok = v.has_value();
      values[i] = v.value_or(0);
    }
    if (!ok) {
      throw InputError(in.where() + ": expected frame_id,left_ns,right_ns (three integers), got '" +
                       line.substr(0, 80) + "'");
    }
    const int64_t* id = &values[0];
    const int64_t* l = &values[1];
    const int64_t* r = &values[2];
    const auto n = static_cast<int64_t>(rows.size());
    if (n >= frame_count) {
      throw InputError(quoted(file) + ": more rows than the " + std::to_string(frame_count) + " frames " +
                       quoted(dir / kMetaFile) + " says");
    }
    if (*id < 0 || (n > 0 && *id <= rows.back().frame_id)) {
      throw InputError(in.where() + ": frame_id " + std::to_string(*id) +
                       (n > 0 ? " does not follow " + std::to_string(rows.back().frame_id) : std::string()) +
                       " (frame ids must be non-negative and increase from row to row)");
    }
    if (*l < 0 || *r < 0) throw InputError(in.where() + ": a timestamp is negative");
    if (!rows.empty() && (*l < rows.back().left_timestamp_ns || *r < rows.back().right_timestamp_ns)) {
      throw InputError(in.where() + ": a timestamp goes back in time (" + std::to_string(*l) + "," +
                       std::to_string(*r) + " after " + std::to_string(rows.back().left_timestamp_ns) + "," +
                       std::to_string(rows.back().right_timestamp_ns) + ")");
    }
    row.frame_id = *id;
    row.left_timestamp_ns = *l;
    row.right_timestamp_ns = *r;
    rows.push_back(row);
  }
  if (static_cast<int64_t>(rows.size()) != frame_count) {
    throw InputError(quoted(file) + ": " + std::to_string(rows.size()) + " rows, but " +
                     quoted(dir / kMetaFile) + " says " + std::to_string(frame_count) + " frames");
  }
  return rows;
}

// ".png", ".pgm"
std::string extension_of(FrameFormat format) {
  return std::string(".") + frame_format_name(format);
}

// Frame files "NNNNNN.png" (or .pgm) with an index below 10^6 (frame_file_name's width; larger indexes
// have more digits); -1 for any other name.
int64_t frame_index_of(const std::string& name, FrameFormat format) {
  if (name.size() < 10 || name.compare(name.size() - 4, 4, extension_of(format)) != 0) return -1;
  const std::string digits = name.substr(0, name.size() - 4);
  if (digits.size() > 12) return -1;
  for (char c : digits)
    if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
  const int64_t index = std::stoll(digits);
  return frame_file_name(index, format) == name ? index : -1;
}

// One listing of the folder (never one lookup per frame meta.yml claims): every frame 0..count-1 is
// there as a regular file, and no other frame file is.
void check_frame_files(const fs::path& dir, const char* side, int64_t frame_count, FrameFormat format) {
  const fs::path folder = dir / side;
  std::error_code ec;
  if (!fs::is_directory(folder, ec))
    throw InputError(quoted(folder) + ": missing folder of " + side + " frames");
  // Names are canonical (frame_index_of), so distinct entries are distinct frames.
  std::vector<int64_t> found;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != extension_of(format)) continue;  // notes, thumbnails: left alone
    const int64_t index = frame_index_of(name, format);
    if (index < 0 || index >= frame_count) {
      throw InputError(
          quoted(entry.path()) + ": unexpected frame file (" + quoted(dir / kMetaFile) + " says " +
          std::to_string(frame_count) + " frames, named " + frame_file_name(0, format) + " to " +
          (frame_count > 0 ? frame_file_name(frame_count - 1, format) : std::string("none")) + ")");
    }
    if (!entry.is_regular_file(ec)) {
      throw InputError(quoted(entry.path()) + ": not a regular file (a frame must be a " +
                       (format == FrameFormat::kPgm ? "PGM" : "PNG") + " file)");
    }
    found.push_back(index);
  }
  if (ec) throw InputError(quoted(folder) + ": cannot list: " + ec.message());
  if (static_cast<int64_t>(found.size()) != frame_count) {
    std::sort(found.begin(), found.end());
    int64_t missing = 0;
    while (missing < static_cast<int64_t>(found.size()) && found[static_cast<size_t>(missing)] == missing)
      ++missing;
    throw InputError(quoted(folder / frame_file_name(missing, format)) + ": missing frame (" +
                     quoted(dir / kMetaFile) + " says " + std::to_string(frame_count) + " frames, " +
                     std::to_string(found.size()) + " are there)");
  }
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

const char* frame_format_name(FrameFormat format) {
  return format == FrameFormat::kPgm ? "pgm" : "png";
}

std::optional<FrameFormat> parse_frame_format(const std::string& name) {
  if (name == "png") return FrameFormat::kPng;
  if (name == "pgm") return FrameFormat::kPgm;
  return std::nullopt;
}

std::string frame_file_name(int64_t index, FrameFormat format) {
  char name[32];
  std::snprintf(name, sizeof name, "%06lld.%s", static_cast<long long>(index), frame_format_name(format));
  return name;
}

RecordingMeta read_meta(const fs::path& dir) {
  const fs::path file = dir / kMetaFile;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(quoted(dir) + ": no such recording folder");
  if (!fs::exists(file, ec))
    throw InputError(quoted(file) + ": missing (is " + quoted(dir) + " a recording?)");
  const YamlFile yml(file, "recording's meta.yml");
  const cv::FileNode& root = yml.root();
  RecordingMeta meta;
  const int64_t width = yml.integer(root, "width", INT32_MIN, INT32_MAX);
  const int64_t height = yml.integer(root, "height", INT32_MIN, INT32_MAX);
  check_frame_size(width, height, quoted(file));
  meta.size = cv::Size(static_cast<int>(width), static_cast<int>(height));
  meta.fps = yml.real(root, "fps", 1e-3, 1e6);
  // frame_file_name's numbers: 10^9 frames is over a year at 30 fps.
  meta.frame_count = yml.integer(root, "frame_count", 0, 1'000'000'000);
  if (yml.has(root, "source")) meta.source = yml.text(root, "source");
  if (yml.has(root, "format") && yml.text(root, "format") != kFormatName)
    yml.fail(std::string("'format' is not ") + kFormatName);
  int64_t version = kFormatVersionPng;
  if (yml.has(root, "version")) {
    version = yml.integer(root, "version", 0, INT32_MAX);
    if (version < kFormatVersionPng || version > kFormatVersion)
      yml.fail("recording format version " + std::to_string(version) + ", this headtrack reads " +
               std::to_string(kFormatVersionPng) + " to " + std::to_string(kFormatVersion));
  }
  if (yml.has(root, "frame_format")) {
    if (version < kFormatVersion)
      yml.fail("'frame_format' needs version " + std::to_string(kFormatVersion) + " (version " +
               std::to_string(version) + " recordings hold PNG frames)");
    const std::string name = yml.text(root, "frame_format");
    const auto format = parse_frame_format(name);
    if (!format) yml.fail("'frame_format' is '" + name + "', expected one of " + kFrameFormatSpellings);
    meta.frame_format = *format;
  } else if (version == kFormatVersion) {
    yml.fail("version " + std::to_string(kFormatVersion) + " needs 'frame_format' (" + kFrameFormatSpellings +
             ")");
  }
  yml.only(root, {"format", "version", "width", "height", "fps", "frame_count", "source", "frame_format"});
  return meta;
}

// ---------------------------------------------------------------------------------------------------
// RecordingSource

RecordingSource::RecordingSource(fs::path dir) : dir_(std::move(dir)) {
  meta_ = read_meta(dir_);
  check_frame_files(dir_, "left", meta_.frame_count, meta_.frame_format);
  check_frame_files(dir_, "right", meta_.frame_count, meta_.frame_format);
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
  const std::string name = frame_file_name(next_, meta_.frame_format);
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
  FrameFormat format = FrameFormat::kPng;
  std::vector<FrameInfo> rows;
  std::vector<unsigned char> encoded;  // reused encoding buffer
  std::vector<int> png_params{cv::IMWRITE_PNG_COMPRESSION, 1};
  std::vector<int> pgm_params{cv::IMWRITE_PXM_BINARY, 1};

  void write_frame(const cv::Mat& image, const char* side, const std::string& name) {
    const bool pgm = format == FrameFormat::kPgm;
    if (!cv::imencode(pgm ? ".pgm" : ".png", image, encoded, pgm ? pgm_params : png_params)) {
      throw InputError(quoted(staging / side / name) + ": cannot encode " + (pgm ? "PGM" : "PNG"));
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
      fs.open(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
      fs << "format" << kFormatName;
      // PNG recordings stay version 1, readable by every headtrack that reads recordings.
      fs << "version" << (format == FrameFormat::kPng ? kFormatVersionPng : kFormatVersion);
      fs << "width" << size.width;
      fs << "height" << size.height;
      fs << "fps" << fps;
      fs << "frame_count" << static_cast<int>(rows.size());
      fs << "source" << source;
      if (format != FrameFormat::kPng) fs << "frame_format" << frame_format_name(format);
      write_file_atomically(file, fs.releaseAndGetString());
    } catch (const cv::Exception& e) {
      throw InputError(quoted(file) + ": cannot write: " + e.msg);
    }
  }

  std::unique_ptr<StagingFolder> folder;  // the staging folder, put in place by finish()
};

RecordingWriter::RecordingWriter(fs::path dir, cv::Size size, double fps, std::string source, bool overwrite,
                                 FrameFormat format)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.format = format;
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
  // Written under a hidden sibling name and put in place in one step (io/atomic_file.hpp); an existing
  // `dir` is replaced only if it is a recording or an empty folder.
  m.folder = std::make_unique<StagingFolder>(m.dir, overwrite, check_replaceable);
  m.staging = m.folder->path();
  std::error_code ec;
  if (!fs::create_directory(m.staging / "left", ec) || !fs::create_directory(m.staging / "right", ec)) {
    throw InputError("cannot create folders in " + quoted(m.staging));
  }
}

RecordingWriter::~RecordingWriter() = default;  // an unfinished staging folder goes with it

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
  const std::string name = frame_file_name(static_cast<int64_t>(m.rows.size()), m.format);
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
  m.folder->commit();
  m.finished = true;
}

}  // namespace headtrack::io
