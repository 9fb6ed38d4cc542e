#include "io/yaml_file.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "io/frame_source.hpp"
#include "io/limits.hpp"
#include "io/text_input.hpp"
#include "io/yaml_subset.hpp"

namespace headtrack::io {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxDepth = 32;

// A key twice in one map, at any depth, or nesting deeper than any headtrack file has.
void check_node(const cv::FileNode& node, const std::string& where, int depth, const YamlFile& file) {
  if (depth > kMaxDepth) file.fail(fmt::format("nested deeper than {} levels at {}", kMaxDepth, where));
  if (node.isMap()) {
    std::set<std::string> seen;
    for (const auto& key : node.keys()) {
      if (!seen.insert(key).second) {
        file.fail(fmt::format("'{}{}' is given twice", where.empty() ? "" : where + ".", key));
      }
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      const cv::FileNode child = *it;
      check_node(child, where.empty() ? child.name() : where + "." + child.name(), depth + 1, file);
    }
  } else if (node.isSeq()) {
    // A matrix's data is a long sequence of numbers: only its items' kinds matter, not their keys.
    for (auto it = node.begin(); it != node.end(); ++it) {
      const cv::FileNode child = *it;
      if (child.isMap() || child.isSeq()) check_node(child, where + "[]", depth + 1, file);
    }
  }
}

std::string kind(const cv::FileNode& n) {
  if (n.isInt()) return "an integer";
  if (n.isReal()) return "a real number";
  if (n.isString()) return fmt::format("the text '{}'", n.string().substr(0, 40));
  if (n.isMap()) return "a map";
  if (n.isSeq()) return "a list";
  return "empty";
}

// OpenCV's parse errors read "NAME(LINE): WHAT", NAME being the text itself for text in memory: "line
// LINE: WHAT" (the directive this reader adds takes the first line; it is counted back out).
std::string parse_error_text(const std::string& err, int added_lines) {
  const size_t close = err.rfind("): ");
  const size_t open = close == std::string::npos ? std::string::npos : err.rfind('(', close);
  if (open == std::string::npos) return err.substr(0, 200);
  const std::string number = err.substr(open + 1, close - open - 1);
  const std::string what = err.substr(close + 3, 200);
  if (number.empty() || number.size() > 9 || number.find_first_not_of("0123456789") != std::string::npos)
    return what;
  return "line " + std::to_string(std::max(1, std::stoi(number) - added_lines)) + ": " + what;
}

std::string number_text(double v) {
  return fmt::format("{:g}", v);
}

}  // namespace

YamlFile::YamlFile(const fs::path& file, const std::string& what)
    : YamlFile(read_input_text(file, kMaxYamlBytes, what), file.string()) {}

YamlFile YamlFile::from_text(const std::string& text, const std::string& name) {
  if (text.size() > kMaxYamlBytes) {
    throw InputError(fmt::format("{}: {} bytes, more than a YAML file may have ({} MiB)", name, text.size(),
                                 kMaxYamlBytes >> 20));
  }
  return YamlFile(text, name);
}

YamlFile::YamlFile(const std::string& text_in, std::string name) : name_(std::move(name)) {
  if (text_in.find('\0') != std::string::npos) fail("holds a NUL byte (a binary file, not YAML)");
  // OpenCV's YAML reader wants its directive first; plain YAML files lack it, so it is added.
  std::string text = text_in.rfind("\xEF\xBB\xBF", 0) == 0 ? text_in.substr(3) : text_in;
  // OpenCV 4.6's parser never returns from some malformed files: it reads only text in the subset of YAML
  // that io/yaml_subset.hpp states (what OpenCV writes and headtrack's files use).
  if (const auto error = yaml_subset_error(text)) fail(*error);
  int added_lines = 0;
  if (text.rfind("%YAML", 0) != 0) {
    text.insert(0, "%YAML:1.0\n");
    added_lines = 1;
  }
  try {
    if (!storage_.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML))
      fail("cannot be parsed as YAML");
  } catch (const cv::Exception& e) {
    fail(fmt::format("not readable as YAML: {}", parse_error_text(e.err, added_lines)));
  } catch (const std::exception&) {
    // OpenCV 4.6's parser can also fail with a standard exception: a key cut short before its colon
    // made it build a string of negative length (std::length_error; found by tests/fuzz/fuzz_scene).
    fail("not readable as YAML (OpenCV's parser gave up on it: a malformed key or value)");
  }
  root_ = storage_.root();
  // An empty document is a map without fields; a list or a value at the top is not a file of fields.
  if (!root_.isMap() && !root_.isNone()) fail("not a YAML map of fields (a list or a value at the top)");
  check_node(root_, "", 0, *this);
}

void YamlFile::fail(const std::string& message) const {
  throw InputError(fmt::format("{}: {}", name_, message));
}

std::string YamlFile::label(std::string_view where, std::string_view key) const {
  return where.empty() ? std::string(key) : fmt::format("{}.{}", where, key);
}

bool YamlFile::has(const cv::FileNode& map, std::string_view key) const {
  const cv::FileNode n = map[std::string(key)];
  return !n.empty() && !n.isNone();
}

cv::FileNode YamlFile::required(const cv::FileNode& map, std::string_view key, std::string_view where) const {
  const cv::FileNode n = map[std::string(key)];
  if (n.empty() || n.isNone()) fail(fmt::format("missing '{}'", label(where, key)));
  return n;
}

int64_t YamlFile::integer_value(const cv::FileNode& n, const std::string& what, int64_t lo,
                                int64_t hi) const {
  int64_t v = 0;
  if (n.isInt()) {
    v = static_cast<int>(n);
  } else if (n.isReal()) {
    // 3.0 is the integer 3; 2.5 is not an integer.
    const double d = n.real();
    if (!std::isfinite(d) || d != std::floor(d) || std::abs(d) > 9.0e15)
      fail(fmt::format("'{}' = {} is not an integer", what, number_text(d)));
    v = static_cast<int64_t>(d);
  } else {
    fail(fmt::format("'{}' is not a number ({}; an integer is expected)", what, kind(n)));
  }
  if (v < lo || v > hi) fail(fmt::format("'{}' = {} is outside [{}, {}]", what, v, lo, hi));
  return v;
}

double YamlFile::real_value(const cv::FileNode& n, const std::string& what, double lo, double hi) const {
  if (!n.isInt() && !n.isReal()) fail(fmt::format("'{}' is not a number ({})", what, kind(n)));
  const double v = n.isInt() ? static_cast<double>(static_cast<int>(n)) : n.real();
  if (!std::isfinite(v)) fail(fmt::format("'{}' is not a finite number", what));
  if (!(v >= lo && v <= hi))
    fail(
        fmt::format("'{}' = {} is outside [{}, {}]", what, number_text(v), number_text(lo), number_text(hi)));
  return v;
}

std::string YamlFile::text_value(const cv::FileNode& n, const std::string& what) const {
  if (!n.isString()) fail(fmt::format("'{}' is {}, not text", what, kind(n)));
  return n.string();
}

int64_t YamlFile::integer(const cv::FileNode& map, std::string_view key, int64_t lo, int64_t hi,
                          std::string_view where) const {
  return integer_value(required(map, key, where), label(where, key), lo, hi);
}

double YamlFile::real(const cv::FileNode& map, std::string_view key, double lo, double hi,
                      std::string_view where) const {
  return real_value(required(map, key, where), label(where, key), lo, hi);
}

bool YamlFile::flag(const cv::FileNode& map, std::string_view key, std::string_view where) const {
  const cv::FileNode n = required(map, key, where);
  if (n.isInt()) {
    const int v = static_cast<int>(n);
    if (v == 0 || v == 1) return v == 1;
  } else if (n.isString()) {
    const std::string s = n.string();
    if (s == "true") return true;
    if (s == "false") return false;
  }
  fail(fmt::format("'{}' is {}, not 0, 1, true or false", label(where, key), kind(n)));
}

std::string YamlFile::text(const cv::FileNode& map, std::string_view key, std::string_view where) const {
  return text_value(required(map, key, where), label(where, key));
}

cv::Point YamlFile::point(const cv::FileNode& map, std::string_view key, int lo, int hi,
                          std::string_view where) const {
  const cv::FileNode n = required(map, key, where);
  const std::string what = label(where, key);
  if (!n.isSeq() || n.size() != 2) fail(fmt::format("'{}' is {}, not a point [x, y]", what, kind(n)));
  return {static_cast<int>(integer_value(n[0], what + "[0]", lo, hi)),
          static_cast<int>(integer_value(n[1], what + "[1]", lo, hi))};
}

cv::Size YamlFile::frame_size(const cv::FileNode& map, std::string_view key) const {
  const cv::FileNode n = required(map, key);
  const std::string what(key);
  if (!n.isSeq() || n.size() != 2) fail(fmt::format("{} must be [width, height]", what));
  const int64_t w = integer_value(n[0], what + "[0]", INT32_MIN, INT32_MAX);
  const int64_t h = integer_value(n[1], what + "[1]", INT32_MIN, INT32_MAX);
  check_frame_size(w, h, fmt::format("{}: {}", name_, what));
  return {static_cast<int>(w), static_cast<int>(h)};
}

cv::Mat YamlFile::matrix(const cv::FileNode& map, std::string_view key, int max_rows, int max_cols,
                         std::string_view where) const {
  const cv::FileNode n = required(map, key, where);
  const std::string what = label(where, key);
  // Checked field by field before FileStorage allocates rows x cols for it.
  if (!n.isMap() || !has(n, "rows") || !has(n, "cols") || !has(n, "data"))
    fail(fmt::format("{} is not a matrix ({}; expected rows, cols, dt and data)", what, kind(n)));
  const auto rows = static_cast<int>(integer(n, "rows", 1, max_rows, what));
  const auto cols = static_cast<int>(integer(n, "cols", 1, max_cols, what));
  const std::string dt = text(n, "dt", what);
  if (dt != "d" && dt != "f" && dt != "i" && dt != "u" && dt != "s" && dt != "c" && dt != "w")
    fail(fmt::format("'{}.dt' = '{}' is not a one-channel element type (d, f, i, ...)", what, dt));
  const cv::FileNode data = n["data"];
  if (!data.isSeq()) fail(fmt::format("'{}.data' is {}, not a list of numbers", what, kind(data)));
  if (data.size() != static_cast<size_t>(rows) * static_cast<size_t>(cols))
    fail(fmt::format("'{}.data' has {} numbers, rows x cols is {}", what, data.size(), rows * cols));
  cv::Mat m(rows, cols, CV_64F);
  int i = 0;
  for (auto it = data.begin(); it != data.end(); ++it, ++i) {
    m.at<double>(i / cols, i % cols) = real_value(*it, fmt::format("{}.data[{}]", what, i), -1e300, 1e300);
  }
  return m;
}

void YamlFile::only(const cv::FileNode& map, std::initializer_list<std::string_view> keys,
                    std::string_view where) const {
  if (!map.isMap()) return;
  for (const auto& k : map.keys()) {
    bool known = false;
    for (const auto& allowed : keys) known = known || k == allowed;
    if (!known) fail(fmt::format("unknown field '{}'", label(where, k)));
  }
}

}  // namespace headtrack::io
