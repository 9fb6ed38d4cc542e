#include "io/yaml_subset.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <vector>

namespace headtrack::io {

namespace {

constexpr size_t kMaxNesting = 32;
constexpr size_t kMaxKeyChars = 256;

struct SubsetError {
  int line;
  std::string what;
};

bool is_key_start(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}

bool is_key_char(char c) {
  return is_key_start(c) || (c >= '0' && c <= '9') || c == '-';
}

std::string shown(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u < 0x20 || u >= 0x7f) return fmt::format("byte 0x{:02x}", u);
  return fmt::format("'{}'", c);
}

std::string spaces(size_t n) {
  return fmt::format("{} space{}", n, n == 1 ? "" : "s");
}

// Where `s` stops being UTF-8 (overlong forms, surrogates and code points past U+10FFFF included), or npos.
size_t invalid_utf8_at(std::string_view s) {
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t n = 0;
    uint32_t cp = 0;
    if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return i;
    }
    for (size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return i;
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (d & 0x3F);
    }
    const uint32_t least[] = {0, 0x80, 0x800, 0x10000};
    if (cp < least[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += n + 1;
  }
  return std::string_view::npos;
}

class Checker {
 public:
  explicit Checker(std::string_view text) : text_(text) {}

  void run() {
    for (size_t start = 0; start < text_.size();) {
      size_t end = text_.find('\n', start);
      if (end == std::string_view::npos) end = text_.size();
      line_ = text_.substr(start, end - start);
      start = end + 1;
      ++line_no_;
      if (!line_.empty() && line_.back() == '\r') line_.remove_suffix(1);
      check_characters();
      if (!flow_.empty()) {
        continue_flow();
      } else {
        block_line();
      }
    }
    if (!flow_.empty()) {
      throw SubsetError{flow_line_, fmt::format("the '{}' opened here is never closed", flow_.front())};
    }
    if (open_ != Open::kNone) no_value();
  }

 private:
  enum class Open { kNone, kBlock, kMatrix };
  enum class Expect { kValue, kValueOrClose, kCommaOrClose, kKey, kKeyOrClose };
  struct Block {
    size_t indent;
    bool list;
  };

  [[noreturn]] void fail(std::string what) const { throw SubsetError{line_no_, std::move(what)}; }

  // A "key:" or "-" line that nothing indented below it follows (OpenCV reads no empty values).
  [[noreturn]] void no_value() const {
    if (open_ == Open::kMatrix) {
      throw SubsetError{
          open_line_,
          fmt::format("'{}' is a matrix (!!opencv-matrix) with no fields indented below it", open_key_)};
    }
    if (open_key_ == "-") {
      throw SubsetError{open_line_,
                        "a list item with no value (a value after '- ', or lines indented below it)"};
    }
    throw SubsetError{open_line_,
                      fmt::format("'{}:' has no value (a value after the colon, or fields or a list "
                                  "indented below it)",
                                  open_key_)};
  }

  char at(size_t p) const { return p < line_.size() ? line_[p] : '\0'; }
  bool end_or_comment(size_t p) const {
    while (p < line_.size() && line_[p] == ' ') ++p;
    return p == line_.size() || (line_[p] == '#' && (p == 0 || line_[p - 1] == ' '));
  }
  size_t skip_spaces(size_t p) const {
    while (p < line_.size() && line_[p] == ' ') ++p;
    return p;
  }

  // Control characters are refused anywhere; a tab only outside comments and quoted text, where the
  // scanners below refuse it.
  void check_characters() const {
    for (char c : line_) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '\r') fail("a carriage return inside the line");
      if ((u < 0x20 && c != '\t') || u == 0x7f) fail(fmt::format("a control character ({})", shown(c)));
    }
  }

  void block_line() {
    const size_t indent = skip_spaces(0);
    if (indent == line_.size() || line_[indent] == '#') return;  // blank or a comment
    if (line_[indent] == '\t') fail("a tab in the indentation (YAML indents with spaces)");
    const std::string_view rest = line_.substr(indent);
    if (rest.substr(0, 1) == "%") {
      if (line_no_ != 1 || indent != 0) fail("a directive ('%...') not on the first line");
      if (rest != "%YAML:1.0" && rest != "%YAML 1.0" && rest != "%YAML 1.1" && rest != "%YAML 1.2")
        fail(fmt::format("the directive '{}' (headtrack reads '%YAML:1.0')", rest.substr(0, 40)));
      return;
    }
    if (indent == 0 && rest.substr(0, 3) == "---") {
      if (seen_content_) {
        fail(
            fmt::format("a document marker ('---') after the fields (line {}); a file holds one YAML "
                        "document",
                        first_line_));
      }
      if (seen_marker_) fail("a second document marker ('---'); a file holds one YAML document");
      if (!end_or_comment(3))
        fail("text after the document marker '---' (the fields go on the lines below it)");
      seen_marker_ = true;
      return;
    }
    if (indent == 0 && rest.substr(0, 3) == "...") {
      if (!end_or_comment(3)) fail("text after the document end marker '...'");
      end_line_ = line_no_;
      return;
    }
    if (end_line_ != 0) fail(fmt::format("text after the end of the document ('...' on line {})", end_line_));
    content_line(indent);
  }

  bool is_item(size_t p) const { return at(p) == '-' && (p + 1 == line_.size() || at(p + 1) == ' '); }

  // A field "key:" at p (the colon followed by a space or the end of the line).
  bool is_entry(size_t p) const {
    if (!is_key_start(at(p))) return false;
    size_t q = p;
    while (is_key_char(at(q))) ++q;
    return at(q) == ':' && (q + 1 == line_.size() || at(q + 1) == ' ');
  }

  void content_line(size_t indent) {
    const bool item = is_item(indent);
    if (!seen_content_) {
      seen_content_ = true;
      first_indent_ = indent;
      first_line_ = line_no_;
      const char c = line_[indent];
      if (c == '<' || c == '{') {
        fail(fmt::format("'{}' at the start: headtrack reads YAML fields ('key: value' lines), not {}", c,
                         c == '<' ? "XML" : "JSON"));
      }
      if (item) fail("a list at the top: a headtrack file is a map of fields ('key: value')");
      blocks_.push_back({indent, false});
      entry(indent);
      return;
    }
    if (indent < first_indent_) {
      fail(
          fmt::format("indented by {}, less than the first field's {} (line {}); the fields of the top map "
                      "line up",
                      spaces(indent), first_indent_, first_line_));
    }
    bool pushed = false;
    if (open_ != Open::kNone) {
      if (indent == open_indent_ && item && open_key_ != "-") {
        fail(
            fmt::format("the list under '{}:' (line {}) lines up with its key: OpenCV reads a list only "
                        "with its items indented deeper than the key",
                        open_key_, open_line_));
      }
      if (indent > open_indent_) {
        if (open_ == Open::kMatrix && item) {
          fail(fmt::format("a list item where the fields of the matrix '{}' (line {}) belong", open_key_,
                           open_line_));
        }
        if (blocks_.size() >= kMaxNesting) fail(fmt::format("nested deeper than {} levels", kMaxNesting));
        blocks_.push_back({indent, item});
        pushed = true;
      } else {
        no_value();
      }
      open_ = Open::kNone;
    }
    if (!pushed) {
      while (blocks_.back().indent > indent) blocks_.pop_back();  // the top block is at first_indent_
      if (blocks_.back().indent != indent) {
        fail(
            fmt::format("indented by {}: the block it would belong to is at {} (a nested block follows "
                        "a 'key:' line)",
                        spaces(indent), spaces(blocks_.back().indent)));
      }
      if (blocks_.back().list && !item) {
        blocks_.pop_back();  // a list lined up under its key ends; the next field of that map
        if (blocks_.empty() || blocks_.back().indent != indent || blocks_.back().list)
          fail("a field where a list item ('- ...') is expected");
      } else if (!blocks_.back().list && item) {
        fail("a list item where a field ('key: value') is expected");
      }
    }
    if (item) {
      list_item(indent);
    } else {
      entry(indent);
    }
  }

  void open_block(Open kind, size_t indent, std::string key) {
    open_ = kind;
    open_indent_ = indent;
    open_line_ = line_no_;
    open_key_ = std::move(key);
  }

  void list_item(size_t dash) {
    const size_t p = skip_spaces(dash + 1);
    if (end_or_comment(p)) {
      open_block(Open::kBlock, dash, "-");
      return;
    }
    if (line_[p] == '\t') fail("a tab after a list item's '-' (YAML indents with spaces)");
    if (is_item(p))
      fail("a list inside a list item on one line ('- - ...'): put the inner list on its own lines");
    if (is_entry(p)) {
      if (blocks_.size() >= kMaxNesting) fail(fmt::format("nested deeper than {} levels", kMaxNesting));
      blocks_.push_back({p, false});  // the item's map: its fields line up under this first one
      entry(p);
      return;
    }
    value(p, dash);
  }

  void entry(size_t p) {
    if (!is_entry(p)) {
      size_t q = p;
      while (q < line_.size() && line_[q] != ' ') ++q;
      const std::string_view word = line_.substr(p, std::min<size_t>(q - p, 40));
      if (!is_key_start(line_[p])) {
        fail(fmt::format("'{}' is not a field: a field's name starts with a letter or '_' (found {})", word,
                         shown(line_[p])));
      }
      fail(fmt::format("'{}' is not a field ('key: value', a name of letters, digits, '_' or '-', then ': ')",
                       word));
    }
    size_t q = p;
    while (is_key_char(at(q))) ++q;
    if (q - p > kMaxKeyChars) fail(fmt::format("a field name longer than {} characters", kMaxKeyChars));
    std::string key(line_.substr(p, q - p));
    const size_t v = skip_spaces(q + 1);
    if (end_or_comment(v)) {
      open_block(Open::kBlock, p, std::move(key));
      return;
    }
    if (line_[v] == '\t') fail(fmt::format("a tab after '{}:' (YAML separates with spaces)", key));
    if (line_.substr(v, 2) == "!!") {
      size_t t = v;
      while (t < line_.size() && line_[t] != ' ') ++t;
      const std::string_view tag = line_.substr(v, t - v);
      if (tag != "!!opencv-matrix") {
        fail(fmt::format("the tag '{}' (headtrack reads '!!opencv-matrix' only)", tag.substr(0, 40)));
      }
      if (!end_or_comment(t))
        fail(fmt::format("text after '{}: {}' (its fields go on the lines below)", key, tag));
      open_block(Open::kMatrix, p, std::move(key));
      return;
    }
    value(v, p);
  }

  // A value at p on a line whose block (key or list item) is at column owner.
  void value(size_t p, size_t owner) {
    const char c = line_[p];
    if (c == '[' || c == '{') {
      flow_owner_ = owner;
      flow_line_ = line_no_;
      flow(p);
      return;
    }
    if (c == '"' || c == '\'') {
      after_value(quoted(p));
      return;
    }
    if (is_item(p)) fail("a list item after a field on one line: put the list on the lines below");
    plain(p, false);
  }

  // "..." or '...' on one line; returns the position after the closing quote.
  size_t quoted(size_t p) const {
    const char q = line_[p];
    for (size_t i = p + 1; i < line_.size(); ++i) {
      const char c = line_[i];
      if (c == q) return i + 1;
      if (c == '\t') fail("a tab in quoted text (write \\t)");
      if (c == '\\' && q == '"') {
        const char e = at(i + 1);
        if (e != '"' && e != '\\' && e != 'n' && e != 't' && e != 'r' && e != '\'') {
          fail(fmt::format(
              "the escape '\\{}' in quoted text (OpenCV reads \\\" \\\\ \\n \\t \\r; write \\\\ for a "
              "backslash)",
              e == '\0' ? std::string() : std::string(1, e)));
        }
        ++i;
      }
    }
    fail(fmt::format("quoted text ({}) not closed on its line", q == '"' ? "\"...\"" : "'...'"));
  }

  // A plain scalar at p; in a flow collection it ends at , ] }; returns the position after it.
  size_t plain(size_t p, bool in_flow) const {
    const char c = line_[p];
    const bool indicator = c == ']' || c == '}' || c == ',' || c == '!' || c == '&' || c == '*' || c == '|' ||
                           c == '>' || c == '%' || c == '@' || c == '`' || c == '?' || c == ':' || c == '#';
    const bool lone_dash = c == '-' && (p + 1 == line_.size() || at(p + 1) == ' ' || at(p + 1) == ',' ||
                                        at(p + 1) == ']' || at(p + 1) == '}');
    if (indicator || lone_dash)
      fail(fmt::format("a value may not start with {} (quote it: \"...\")", shown(c)));
    size_t i = p;
    for (; i < line_.size(); ++i) {
      const char d = line_[i];
      if (d == ' ' && at(i + 1) == '#') break;
      if (d == '\t') fail("a tab in a value (quote the value)");
      if (d == ':') {
        fail(at(i + 1) == ' ' || i + 1 == line_.size()
                 ? "': ' inside a value (quote the value, or give the field on its own line)"
                 : "':' inside an unquoted value (quote the value: \"...\")");
      }
      if (in_flow && (d == ',' || d == ']' || d == '}' || d == ' ')) break;  // OpenCV misreads "[1 2]"
      if (d == '[' || d == ']' || d == '{' || d == '}')
        fail(fmt::format("'{}' inside a value (quote the value)", d));
      if (d == '"' || d == '\'') {
        if (in_flow) fail("a quote inside a value (quote the whole value)");
      }
    }
    if (!in_flow) after_value(i);
    return i;
  }

  void after_value(size_t p) const {
    p = skip_spaces(p);
    if (!end_or_comment(p)) {
      fail(fmt::format("text after the value: '{}'", line_.substr(p, 40)));
    }
  }

  void continue_flow() {
    const size_t indent = skip_spaces(0);
    if (indent == line_.size() || line_[indent] == '#') return;
    if (indent <= flow_owner_) {
      fail(
          fmt::format("the '{}' opened on line {} is not closed (the lines inside it are indented deeper "
                      "than its key)",
                      flow_.front(), flow_line_));
    }
    flow(indent);
  }

  // Flow lists and maps, from p to the end of the line; they may go on over the next lines.
  void flow(size_t p) {
    while (p < line_.size()) {
      const char c = line_[p];
      if (c == ' ') {
        ++p;
        continue;
      }
      if (c == '\t') fail("a tab inside a list or map (YAML separates with spaces)");
      if (c == '#') {
        if (line_[p - 1] != ' ') fail("'#' inside a list or map (quote the value)");
        return;  // a comment to the end of the line
      }
      const char top = flow_.empty() ? '\0' : flow_.back();
      const bool closes = (c == ']' && top == '[') || (c == '}' && top == '{');
      if (c == '[' || c == '{') {
        if (!flow_.empty() && expect_ != Expect::kValue && expect_ != Expect::kValueOrClose)
          fail(fmt::format("'{}' where {} is expected", c, expected()));
        if (flow_.size() >= kMaxNesting)
          fail(fmt::format("lists or maps nested deeper than {}", kMaxNesting));
        flow_.push_back(c);
        expect_ = c == '[' ? Expect::kValueOrClose : Expect::kKeyOrClose;
        ++p;
        continue;
      }
      switch (expect_) {
        case Expect::kValue:
        case Expect::kValueOrClose:
          if (closes && expect_ == Expect::kValueOrClose) break;
          if (c == '"' || c == '\'') {
            p = quoted(p);
          } else {
            p = plain(p, true);
          }
          expect_ = Expect::kCommaOrClose;
          continue;
        case Expect::kCommaOrClose:
          if (c == ',') {
            expect_ = top == '[' ? Expect::kValue : Expect::kKey;
            ++p;
            continue;
          }
          if (!closes)
            fail(fmt::format("{} where ',' or '{}' is expected", shown(c), top == '[' ? ']' : '}'));
          break;
        case Expect::kKey:
        case Expect::kKeyOrClose: {
          if (closes && expect_ == Expect::kKeyOrClose) break;
          if (!is_key_start(c))
            fail(fmt::format("{} where a field's name is expected in '{{...}}'", shown(c)));
          size_t q = p;
          while (is_key_char(at(q))) ++q;
          if (q - p > kMaxKeyChars) fail(fmt::format("a field name longer than {} characters", kMaxKeyChars));
          if (at(q) != ':' || (q + 1 < line_.size() && at(q + 1) != ' ')) {
            fail(fmt::format("'{}' in '{{...}}' is not followed by ': '",
                             line_.substr(p, std::min<size_t>(q - p, 40))));
          }
          p = q + 1;
          expect_ = Expect::kValue;
          continue;
        }
      }
      // c closes the innermost list or map.
      flow_.pop_back();
      ++p;
      expect_ = Expect::kCommaOrClose;
      if (flow_.empty()) {
        after_value(p);
        return;
      }
    }
  }

  std::string expected() const {
    switch (expect_) {
      case Expect::kCommaOrClose:
        return "',' or the end of the list or map";
      case Expect::kKey:
      case Expect::kKeyOrClose:
        return "a field's name";
      default:
        return "a value";
    }
  }

  std::string_view text_;
  std::string_view line_;
  int line_no_ = 0;
  std::vector<Block> blocks_;
  Open open_ = Open::kNone;
  size_t open_indent_ = 0;
  int open_line_ = 0;
  std::string open_key_;
  std::vector<char> flow_;
  Expect expect_ = Expect::kValue;
  size_t flow_owner_ = 0;
  int flow_line_ = 0;
  bool seen_content_ = false;
  bool seen_marker_ = false;
  int end_line_ = 0;
  size_t first_indent_ = 0;
  int first_line_ = 0;
};

}  // namespace

std::optional<std::string> yaml_subset_error(std::string_view text) {
  if (const size_t bad = invalid_utf8_at(text); bad != std::string_view::npos) {
    size_t line = 1;
    for (size_t i = 0; i < bad; ++i) line += text[i] == '\n' ? 1 : 0;
    return fmt::format("line {}: not UTF-8 text (byte 0x{:02x})", line,
                       static_cast<unsigned char>(text[bad]));
  }
  try {
    Checker(text).run();
  } catch (const SubsetError& e) {
    return fmt::format("line {}: {}", e.line, e.what);
  }
  return std::nullopt;
}

}  // namespace headtrack::io
