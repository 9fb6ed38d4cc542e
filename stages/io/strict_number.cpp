#include "io/strict_number.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

namespace headtrack::io {

std::optional<double> parse_real(std::string_view s) {
  if (s.empty()) return std::nullopt;
  // from_chars takes no '+' and no spaces; it does take "nan" and "inf", refused below, and never hex in
  // the general format.
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int64_t> parse_integer(std::string_view s) {
  if (s.empty()) return std::nullopt;
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<bool> parse_flag(std::string_view s) {
  if (s == "0") return false;
  if (s == "1") return true;
  return std::nullopt;
}

std::vector<std::string_view> split_fields(std::string_view line, char separator) {
  std::vector<std::string_view> out;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t at = line.find(separator, begin);
    if (at == std::string_view::npos) {
      out.push_back(line.substr(begin));
      return out;
    }
    out.push_back(line.substr(begin, at - begin));
    begin = at + 1;
  }
}

}  // namespace headtrack::io
