// Small self-contained SVG plots for the latency report: inline <svg> elements for an HTML page, with no
// scripts, fonts or links (the page opens in a browser with no network). No xmlns attribute either:
// inline SVG in HTML does not need one.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace headtrack::profiling::svg {

// &, <, >, " and ' as entities.
std::string escape(std::string_view text);

// "Nice" tick positions (1, 2, 5 x 10^k steps) covering [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target);

// A histogram of latencies (values in ns, drawn in microseconds) over [min, p99.9]; values above p99.9
// are counted in the last bar, which the caption says.
std::string histogram(std::string_view title, std::span<const int64_t> values_ns, int bins = 40);

// A line of y against x. With more points than `max_points`, x is cut into max_points buckets and each
// draws the bucket's maximum (spikes stay visible); the caption says so.
std::string line_plot(std::string_view title, std::span<const double> x, std::span<const double> y,
                      std::string_view x_label, std::string_view y_label, std::size_t max_points = 2000);

// A band per run of equal values: `levels[i]` (0..names.size()-1) holds from x[i] to x[i+1]; each level
// has its own colour and a legend entry.
std::string level_strip(std::string_view title, std::span<const double> x, std::span<const uint8_t> levels,
                        std::span<const std::string_view> names, std::string_view x_label);

// One chart comparing several latencies on one logarithmic microsecond scale: per row a bar to its p50
// and a lighter one to its p99, both labelled with their values. Each bar is <rect class="p50"|"p99"
// data-row="NAME" data-us="VALUE">, for tests and tools.
struct PercentileBar {
  std::string name;
  int64_t p50_ns = 0;
  int64_t p99_ns = 0;
};
std::string percentile_bars(std::string_view title, std::span<const PercentileBar> rows);

}  // namespace headtrack::profiling::svg
