#include "profiling/latency_log.hpp"

#include <charconv>
#include <fstream>
#include <optional>
#include <string_view>

#include "io/frame_source.hpp"
#include "io/text_input.hpp"

namespace headtrack::profiling {
namespace {

namespace e = headtrack::engine;

// What one CSV column holds.
struct Column {
  enum class Kind { frame_id, camera, arrival, stage_start, stage_end, output, mode, drop } kind;
  std::size_t stage = 0;
};

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t begin = 0;
  for (;;) {
    const auto comma = line.find(',', begin);
    if (comma == std::string_view::npos) {
      out.push_back(line.substr(begin));
      return out;
    }
    out.push_back(line.substr(begin, comma - begin));
    begin = comma + 1;
  }
}

std::optional<int64_t> parse_int(std::string_view s) {
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) {
    return std::nullopt;
  }
  return v;
}

std::optional<Column> column_of(std::string_view name) {
  using K = Column::Kind;
  if (name == "frame_id") {
    return Column{K::frame_id};
  }
  if (name == "camera_ns") {
    return Column{K::camera};
  }
  if (name == "arrival_ns") {
    return Column{K::arrival};
  }
  if (name == "output_ns") {
    return Column{K::output};
  }
  if (name == "mode") {
    return Column{K::mode};
  }
  if (name == "drop") {
    return Column{K::drop};
  }
  for (const auto& [suffix, kind] : {std::pair{std::string_view("_start_ns"), K::stage_start},
                                     std::pair{std::string_view("_end_ns"), K::stage_end}}) {
    if (name.size() > suffix.size() && name.ends_with(suffix)) {
      if (const auto s = e::parse_stage(name.substr(0, name.size() - suffix.size()))) {
        return Column{kind, e::index_of(*s)};
      }
    }
  }
  return std::nullopt;
}

constexpr int64_t kMaxTime = int64_t{1} << 62;

class Parser {
 public:
  explicit Parser(std::string name) : name_(std::move(name)) {}

  [[noreturn]] void fail(const std::string& why) const {
    throw LatencyLogError(name_ + (line_no_ > 0 ? ":" + std::to_string(line_no_) : std::string()) + ": " +
                          why);
  }

  LatencyLog parse(std::istream& stream) {
    io::TextLines in(stream, name_);
    LatencyLog log;
    log.name = name_;
    std::string line;
    if (!next(in, line)) {
      line_no_ = 0;
      fail("empty file, not a headtrack latency log");
    }
    if (!line.starts_with(e::kLatencyLogMagicPrefix)) {
      fail("not a headtrack latency log (the first line is not '" + std::string(e::kLatencyLogMagic) + "')");
    }
    const std::string_view v = std::string_view(line).substr(e::kLatencyLogMagicPrefix.size());
    if (v == "1") {
      log.version = 1;
    } else if (v == "2") {
      log.version = 2;
    } else {
      fail("unsupported version: '" + line + "' (this build reads versions 1 and 2)");
    }
    // Metadata lines up to the column row.
    for (;;) {
      if (!next(in, line)) {
        fail("ends before the column row");
      }
      if (!line.starts_with("#")) {
        break;
      }
      const std::string_view kv = std::string_view(line).substr(line.starts_with("# ") ? 2 : 1);
      const auto eq = kv.find('=');
      if (eq == std::string_view::npos) {
        continue;  // a comment
      }
      const auto key = kv.substr(0, eq);
      const auto value = kv.substr(eq + 1);
      if (key == "run_mode") {
        if (value == "replay") {
          log.run_mode = e::RunMode::replay;
        } else if (value == "live") {
          log.run_mode = e::RunMode::live;
        } else {
          fail("run_mode '" + std::string(value) + "' is neither replay nor live");
        }
      } else if (key == "camera_clock") {
        if (value != "host" && value != "camera") {
          fail("camera_clock '" + std::string(value) + "' is neither host nor camera");
        }
        log.camera_clock_is_host = value == "host";
      } else if (key == "source") {
        log.source = std::string(value);
      }
    }
    parse_columns(line);
    bool ended = false;
    while (next(in, line)) {
      if (line.empty()) {
        continue;
      }
      if (line.starts_with("# end ")) {
        parse_end(line, log);
        ended = true;
        break;
      }
      if (line.starts_with("#")) {
        continue;
      }
      log.records.push_back(parse_row(line));
    }
    if (!ended) {
      fail("incomplete: no '# end' line (the run did not close its log)");
    }
    while (next(in, line)) {
      if (!line.empty()) {
        fail("text after the '# end' line");
      }
    }
    return log;
  }

 private:
  bool next(io::TextLines& in, std::string& line) {
    try {
      if (!in.next(line)) {
        return false;
      }
    } catch (const io::InputError& e) {
      throw LatencyLogError(e.what());
    }
    line_no_ = static_cast<std::size_t>(in.line_number());
    return true;
  }

  void parse_columns(const std::string& line) {
    bool seen[8] = {};
    for (const auto name : split(line)) {
      const auto c = column_of(name);
      if (!c) {
        fail("unknown column '" + std::string(name) + "'");
      }
      columns_.push_back(*c);
      if (c->kind != Column::Kind::stage_start && c->kind != Column::Kind::stage_end) {
        seen[static_cast<int>(c->kind)] = true;
      }
    }
    for (const auto& [kind, name] :
         {std::pair{Column::Kind::frame_id, "frame_id"}, std::pair{Column::Kind::mode, "mode"},
          std::pair{Column::Kind::drop, "drop"}}) {
      if (!seen[static_cast<int>(kind)]) {
        fail(std::string("no '") + name + "' column");
      }
    }
  }

  e::LatencyRecord parse_row(const std::string& line) {
    const auto fields = split(line);
    if (fields.size() != columns_.size()) {
      fail(std::to_string(fields.size()) + " fields, the column row has " + std::to_string(columns_.size()));
    }
    e::LatencyRecord r;
    for (std::size_t i = 0; i < fields.size(); ++i) {
      const auto f = fields[i];
      using K = Column::Kind;
      const Column& c = columns_[i];
      if (c.kind == K::mode) {
        const auto m = e::parse_mode(f);
        if (!m) {
          fail("mode '" + std::string(f) + "' is not none, recognize or track");
        }
        r.mode = *m;
        continue;
      }
      if (c.kind == K::drop) {
        const auto d = e::parse_drop_reason(f);
        if (!d) {
          fail("unknown drop reason '" + std::string(f) + "'");
        }
        r.drop = *d;
        continue;
      }
      int64_t v = e::kNoTime;
      if (!f.empty()) {
        const auto parsed = parse_int(f);
        if (!parsed) {
          fail("field " + std::to_string(i + 1) + " '" + std::string(f.substr(0, 40)) +
               "' is not an integer");
        }
        v = *parsed;
        // Steady-clock times (ns since boot) and frame ids: never negative, and far below 2^62 (146 years),
        // so that the difference of any two cannot overflow.
        if (v < 0 || v >= kMaxTime) {
          fail("field " + std::to_string(i + 1) + " '" + std::string(f.substr(0, 40)) +
               "' is outside [0, 2^62): not a time of this log");
        }
      } else if (c.kind == K::frame_id) {
        fail("empty frame_id");
      }
      switch (c.kind) {
        case K::frame_id:
          r.frame_id = v;
          break;
        case K::camera:
          r.camera_ns = v;
          break;
        case K::arrival:
          r.arrival_ns = v;
          break;
        case K::stage_start:
          r.start_ns[c.stage] = v;
          break;
        case K::stage_end:
          r.end_ns[c.stage] = v;
          break;
        case K::output:
          r.output_ns = v;
          break;
        case K::mode:
        case K::drop:
          break;
      }
    }
    return r;
  }

  void parse_end(const std::string& line, LatencyLog& log) {
    std::optional<int64_t> records;
    std::optional<int64_t> lost;
    for (const auto part : split_spaces(std::string_view(line).substr(6))) {
      const auto eq = part.find('=');
      if (eq == std::string_view::npos) {
        continue;
      }
      const auto value = parse_int(part.substr(eq + 1));
      if (part.substr(0, eq) == "records") {
        records = value;
      }
      if (part.substr(0, eq) == "lost") {
        lost = value;
      }
    }
    if (!records || !lost || *records < 0 || *lost < 0) {
      fail("malformed end line '" + line + "'");
    }
    if (static_cast<std::size_t>(*records) != log.records.size()) {
      fail("the end line says " + std::to_string(*records) + " records, the file holds " +
           std::to_string(log.records.size()));
    }
    log.lost = static_cast<uint64_t>(*lost);
  }

  static std::vector<std::string_view> split_spaces(std::string_view s) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < s.size()) {
      while (i < s.size() && s[i] == ' ') {
        ++i;
      }
      const std::size_t b = i;
      while (i < s.size() && s[i] != ' ') {
        ++i;
      }
      if (i > b) {
        out.push_back(s.substr(b, i - b));
      }
    }
    return out;
  }

  std::string name_;
  std::size_t line_no_ = 0;
  std::vector<Column> columns_;
};

}  // namespace

LatencyLog parse_latency_log(std::istream& in, const std::string& name) {
  return Parser(name).parse(in);
}

LatencyLog read_latency_log(const std::filesystem::path& path) {
  try {
    io::check_input_file(path, io::kMaxCsvBytes, "latency log");
  } catch (const io::InputError& e) {
    throw LatencyLogError(e.what());
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw LatencyLogError(path.string() + ": cannot open for reading");
  }
  return parse_latency_log(in, path.string());
}

}  // namespace headtrack::profiling
