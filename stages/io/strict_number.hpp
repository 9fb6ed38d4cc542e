// Strict number parsing for every text field and flag: the whole text must be the number (no leading or
// trailing characters, no spaces), reals must be finite decimals ("nan", "inf", "1e400", "0x10" are not
// numbers), integers must be integers ("2.5", "1e3" are not), flags must be 0 or 1.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace headtrack::io {

std::optional<double> parse_real(std::string_view text);
std::optional<int64_t> parse_integer(std::string_view text);
// "0" or "1".
std::optional<bool> parse_flag(std::string_view text);

// The fields of one line split at `separator`: "a,,b," is {"a", "", "b", ""} (no quoting).
std::vector<std::string_view> split_fields(std::string_view line, char separator);

}  // namespace headtrack::io
