#include "cli.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <opencv2/core.hpp>
#include <utility>
#include <vector>

namespace headtrack::app {
namespace {

std::vector<std::pair<int, AddCommandFn>>& registry() {
  static std::vector<std::pair<int, AddCommandFn>> commands;
  return commands;
}

// "nan", "inf", "1e999": CLI11 reads them into a double, and CLI::Range(a, b) lets NaN through.
std::string finite_or_why(std::string& value) {
  // Lists ("x,y,z") are checked item by item; what is not a number at all is left to CLI11's own check.
  for (size_t begin = 0; begin <= value.size();) {
    const size_t end = std::min(value.find(',', begin), value.size());
    const std::string item = value.substr(begin, end - begin);
    errno = 0;
    char* stop = nullptr;
    const double v = std::strtod(item.c_str(), &stop);
    if (!item.empty() && stop == item.c_str() + item.size() && (!std::isfinite(v) || errno == ERANGE))
      return "'" + item + "' is not a finite number";
    begin = end + 1;
  }
  return {};
}

void require_finite_numbers(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_name().find("FLOAT") == std::string::npos) continue;
    opt->check(CLI::Validator(finite_or_why, "FINITE"));
  }
  for (CLI::App* sub : app.get_subcommands({})) require_finite_numbers(*sub);
}

}  // namespace

CLI::Validator at_least(double lo) {
  return CLI::Validator(
      [lo](std::string& text) -> std::string {
        double v = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v))
          return fmt::format("'{}' is not a number", text);
        if (v < lo) return fmt::format("{} is below {:g}", text, lo);
        return {};
      },
      fmt::format("NUMBER >= {:g}", lo));
}

void add_frame_format_option(CLI::App& cmd, std::string& format) {
  cmd.add_option("--frame-format", format,
                 "How frames are stored: png (zlib level 1, the smaller) or pgm (binary PGM, 1.5-1.7x the "
                 "bytes, decoded over 100x faster: training from a pgm recording takes about a tenth of the "
                 "time; default png)")
      ->check(CLI::IsMember({"png", "pgm"}));
}

CLI::Validator whole_at_least(long long lo) {
  return CLI::Validator(
      [lo](std::string& text) -> std::string {
        long long v = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
        if (ec != std::errc() || end != text.data() + text.size())
          return fmt::format("'{}' is not a whole number", text);
        if (v < lo) return fmt::format("{} is below {}", text, lo);
        return {};
      },
      fmt::format("INT >= {}", lo));
}

CommandRegistration::CommandRegistration(int order, AddCommandFn add) {
  registry().emplace_back(order, add);
}

void add_registered_commands(CLI::App& app) {
  auto commands = registry();
  std::stable_sort(commands.begin(), commands.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [order, add] : commands) add(app);
  require_finite_numbers(app);
}

std::string user_message(const std::exception& e) {
  if (const auto* cv = dynamic_cast<const cv::Exception*>(&e)) {
    std::string text = cv->err.empty() ? std::string("an internal failure") : cv->err;
    if (!cv->func.empty()) text += " (in OpenCV's " + cv->func + ")";
    return "OpenCV: " + text;
  }
  return e.what();
}

}  // namespace headtrack::app
