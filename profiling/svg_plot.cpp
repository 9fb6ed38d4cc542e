#include "profiling/svg_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace headtrack::profiling::svg {
namespace {

// Plot geometry: the drawing area inside the margins of a kWidth x kHeight picture.
constexpr double kWidth = 720;
constexpr double kHeight = 260;
constexpr double kLeft = 70;
constexpr double kRight = 20;
constexpr double kTop = 30;
constexpr double kBottom = 50;
constexpr double kPlotW = kWidth - kLeft - kRight;
constexpr double kPlotH = kHeight - kTop - kBottom;

constexpr std::string_view kPalette[] = {"#9e9e9e", "#e6862e", "#2e7be6", "#3aa64a", "#c23b3b", "#8a4fc2"};

std::string format_tick(double v) {
  if (v == 0) {
    return "0";
  }
  const double a = std::fabs(v);
  if (a >= 1000 || a == std::floor(a)) {
    return fmt::format("{:.0f}", v);
  }
  if (a >= 10) {
    return fmt::format("{:.1f}", v);
  }
  if (a >= 1) {
    return fmt::format("{:.2f}", v);
  }
  return fmt::format("{:.3g}", v);
}

struct Frame {
  double x0, x1, y0, y1;  // data range
  double px(double x) const { return kLeft + (x1 > x0 ? (x - x0) / (x1 - x0) : 0.5) * kPlotW; }
  double py(double y) const { return kTop + kPlotH - (y1 > y0 ? (y - y0) / (y1 - y0) : 0.0) * kPlotH; }
};

std::string open_svg(std::string_view title) {
  return fmt::format(
      "<svg class=\"plot\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" role=\"img\">\n"
      "<title>{2}</title>\n<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n"
      "<text x=\"{3}\" y=\"18\" font-size=\"14\" font-family=\"sans-serif\" "
      "font-weight=\"bold\">{2}</text>\n",
      kWidth, kHeight, escape(title), kLeft);
}

// Axes, ticks and labels for a frame.
std::string axes(const Frame& f, std::string_view x_label, std::string_view y_label, bool y_ticks = true) {
  std::string s = fmt::format(
      "<g font-size=\"11\" font-family=\"sans-serif\" fill=\"#333333\">\n"
      "<line x1=\"{0}\" y1=\"{1}\" x2=\"{2}\" y2=\"{1}\" stroke=\"#333333\"/>\n"
      "<line x1=\"{0}\" y1=\"{3}\" x2=\"{0}\" y2=\"{1}\" stroke=\"#333333\"/>\n",
      kLeft, kTop + kPlotH, kLeft + kPlotW, kTop);
  for (const double t : nice_ticks(f.x0, f.x1, 8)) {
    const double x = f.px(t);
    s += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#333333\"/>"
        "<text x=\"{0:.1f}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
        x, kTop + kPlotH, kTop + kPlotH + 4, kTop + kPlotH + 16, format_tick(t));
  }
  if (y_ticks) {
    for (const double t : nice_ticks(f.y0, f.y1, 5)) {
      const double y = f.py(t);
      s += fmt::format(
          "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#dddddd\"/>"
          "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
          kLeft, y, kLeft + kPlotW, kLeft - 6, y + 4, format_tick(t));
    }
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", kLeft + kPlotW / 2,
                   kHeight - 12, escape(x_label));
  if (!y_label.empty()) {
    s += fmt::format(
        "<text x=\"14\" y=\"{0}\" text-anchor=\"middle\" transform=\"rotate(-90 14 {0})\">{1}</text>\n",
        kTop + kPlotH / 2, escape(y_label));
  }
  s += "</g>\n";
  return s;
}

std::string caption(std::string_view text) {
  return fmt::format(
      "<text x=\"{}\" y=\"{}\" font-size=\"10\" font-family=\"sans-serif\" fill=\"#666666\" "
      "text-anchor=\"end\">{}</text>\n",
      kWidth - kRight, 18, escape(text));
}

std::string empty_plot(std::string_view title, std::string_view why) {
  return open_svg(title) +
         fmt::format(
             "<text x=\"{}\" y=\"{}\" font-size=\"12\" font-family=\"sans-serif\" text-anchor=\"middle\" "
             "fill=\"#666666\">{}</text>\n</svg>\n",
             kWidth / 2, kHeight / 2, escape(why));
}

}  // namespace

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || target < 1 || !std::isfinite(lo) || !std::isfinite(hi)) {
    if (std::isfinite(lo)) {
      ticks.push_back(lo);
    }
    return ticks;
  }
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (const double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) {
      break;
    }
  }
  // Ticks by index, never by adding the step: far from zero a step below the spacing of doubles would
  // add nothing and the loop would never end (a log with times of 8e18 ns did that).
  const double first = std::ceil(lo / step);
  const double last = std::floor(hi / step + 1e-9);
  if (!(last >= first) || last - first > 1000) {
    ticks.push_back(lo);
    if (hi != lo) ticks.push_back(hi);
    return ticks;
  }
  // The count in an integer: far from zero k + 1 == k in doubles too.
  const auto count = static_cast<int>(last - first);
  for (int i = 0; i <= count; ++i) {
    const double t = (first + i) * step;
    if (!ticks.empty() && t <= ticks.back()) continue;  // steps too fine to tell apart here
    ticks.push_back(t == 0 ? 0 : t);
  }
  if (ticks.empty()) ticks.push_back(lo);
  return ticks;
}

std::string histogram(std::string_view title, std::span<const int64_t> values_ns, int bins) {
  if (values_ns.empty()) {
    return empty_plot(title, "no frames stamped this stage");
  }
  std::vector<int64_t> sorted(values_ns.begin(), values_ns.end());
  std::sort(sorted.begin(), sorted.end());
  const double lo = static_cast<double>(sorted.front()) / 1000.0;
  const std::size_t rank = std::max<std::size_t>(1, (sorted.size() * 999 + 999) / 1000);
  double hi = static_cast<double>(sorted[rank - 1]) / 1000.0;
  if (hi <= lo) {
    hi = lo + 1.0;
  }
  bins = std::max(bins, 1);
  std::vector<std::size_t> counts(static_cast<std::size_t>(bins), 0);
  std::size_t above = 0;
  const double width = (hi - lo) / bins;
  for (const int64_t v : sorted) {
    const double us = static_cast<double>(v) / 1000.0;
    if (us > hi) {
      ++above;
    }
    auto b = static_cast<long>((us - lo) / width);
    b = std::clamp<long>(b, 0, bins - 1);
    ++counts[static_cast<std::size_t>(b)];
  }
  const std::size_t top = *std::max_element(counts.begin(), counts.end());
  const Frame f{lo, hi, 0, static_cast<double>(top)};
  std::string s = open_svg(title);
  s += caption(fmt::format("{} frames; last bar includes {} above p99.9", sorted.size(), above));
  s += axes(f, "latency (\u00b5s)", "frames");
  s += "<g fill=\"#2e7be6\">\n";
  for (int b = 0; b < bins; ++b) {
    const auto c = counts[static_cast<std::size_t>(b)];
    if (c == 0) {
      continue;
    }
    const double x0 = f.px(lo + b * width);
    const double x1 = f.px(lo + (b + 1) * width);
    const double y = f.py(static_cast<double>(c));
    s += fmt::format(
        "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\"><title>{} "
        "frames</title></rect>\n",
        x0, y, std::max(x1 - x0 - 1.0, 0.5), kTop + kPlotH - y, c);
  }
  s += "</g>\n</svg>\n";
  return s;
}

std::string line_plot(std::string_view title, std::span<const double> x, std::span<const double> y,
                      std::string_view x_label, std::string_view y_label, std::size_t max_points) {
  const std::size_t n = std::min(x.size(), y.size());
  if (n == 0) {
    return empty_plot(title, "no frames");
  }
  std::vector<double> px;
  std::vector<double> py;
  std::string note = fmt::format("{} frames", n);
  if (max_points > 0 && n > max_points) {
    const std::size_t per = (n + max_points - 1) / max_points;
    for (std::size_t i = 0; i < n; i += per) {
      const std::size_t end = std::min(n, i + per);
      px.push_back(x[i]);
      py.push_back(*std::max_element(y.begin() + static_cast<std::ptrdiff_t>(i),
                                     y.begin() + static_cast<std::ptrdiff_t>(end)));
    }
    note += fmt::format("; each point is the maximum of {} frames", per);
  } else {
    px.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    py.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
  }
  const auto [xmin, xmax] = std::minmax_element(px.begin(), px.end());
  const double ymax = *std::max_element(py.begin(), py.end());
  const Frame f{*xmin, *xmax > *xmin ? *xmax : *xmin + 1, 0, ymax > 0 ? ymax * 1.05 : 1};
  std::string s = open_svg(title);
  s += caption(note);
  s += axes(f, x_label, y_label);
  s += "<polyline fill=\"none\" stroke=\"#c23b3b\" stroke-width=\"1\" points=\"";
  for (std::size_t i = 0; i < px.size(); ++i) {
    s += fmt::format("{:.1f},{:.1f} ", f.px(px[i]), f.py(py[i]));
  }
  s += "\"/>\n</svg>\n";
  return s;
}

std::string level_strip(std::string_view title, std::span<const double> x, std::span<const uint8_t> levels,
                        std::span<const std::string_view> names, std::string_view x_label) {
  const std::size_t frames = std::min(x.size(), levels.size());
  if (frames == 0) {
    return empty_plot(title, "no frames");
  }
  // Beyond 2000 frames, one band cell per bucket of frames, showing the bucket's lowest level (for modes:
  // none < recognize < track, so a short loss of lock stays visible).
  constexpr std::size_t kMaxCells = 2000;
  std::vector<double> cx;
  std::vector<uint8_t> cl;
  const std::size_t per = frames > kMaxCells ? (frames + kMaxCells - 1) / kMaxCells : 1;
  for (std::size_t i = 0; i < frames; i += per) {
    const std::size_t end = std::min(frames, i + per);
    cx.push_back(x[i]);
    cl.push_back(*std::min_element(levels.begin() + static_cast<std::ptrdiff_t>(i),
                                   levels.begin() + static_cast<std::ptrdiff_t>(end)));
  }
  x = cx;
  levels = cl;
  const std::size_t n = cx.size();
  const double x0 = x.front();
  double x1 = x[n - 1];
  // The last frame lasts as long as the one before it.
  const double last_step = n > 1 ? x[n - 1] - x[n - 2] : 1.0;
  x1 += last_step > 0 ? last_step : 1.0;
  const Frame f{x0, x1, 0, 1};
  std::string s = open_svg(title);
  s += axes(f, x_label, "", false);
  const double band_y = kTop + 10;
  const double band_h = kPlotH - 40;
  std::size_t runs = 0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i + 1;
    while (j < n && levels[j] == levels[i]) {
      ++j;
    }
    const double a = f.px(x[i]);
    const double b = f.px(j < n ? x[j] : x1);
    const auto colour = kPalette[levels[i] % std::size(kPalette)];
    const std::string_view name = levels[i] < names.size() ? names[levels[i]] : std::string_view("?");
    s += fmt::format(
        "<rect x=\"{:.2f}\" y=\"{}\" width=\"{:.2f}\" height=\"{}\" fill=\"{}\"><title>{}: {} "
        "frames</title></rect>\n",
        a, band_y, std::max(b - a, 0.2), band_h, colour, escape(name), j - i);
    ++runs;
    i = j;
  }
  // Legend under the band.
  double lx = kLeft;
  for (std::size_t k = 0; k < names.size(); ++k) {
    s += fmt::format(
        "<rect x=\"{:.0f}\" y=\"{}\" width=\"12\" height=\"12\" fill=\"{}\"/>"
        "<text x=\"{:.0f}\" y=\"{}\" font-size=\"11\" font-family=\"sans-serif\">{}</text>\n",
        lx, band_y + band_h + 8, kPalette[k % std::size(kPalette)], lx + 16, band_y + band_h + 18,
        escape(names[k]));
    lx += 110;
  }
  s += caption(per > 1 ? fmt::format("{} frames, each cell {} frames (its lowest level)", frames, per)
                       : fmt::format("{} frames, {} changes", frames, runs > 0 ? runs - 1 : 0));
  s += "</svg>\n";
  return s;
}

std::string percentile_bars(std::string_view title, std::span<const PercentileBar> rows) {
  if (rows.empty()) return empty_plot(title, "no stage was measured");
  // Geometry of its own: a label column wide enough for "end to end: camera -> output", a row per bar.
  constexpr double kLabelW = 230, kValueW = 150, kRowH = 24, kTopM = 48, kBottomM = 40;
  const double width = kWidth + 80;
  const double plot_w = width - kLabelW - kValueW;
  const double height = kTopM + kRowH * static_cast<double>(rows.size()) + kBottomM;
  // The scale: whole decades around every value (in us), at least 0.1 us.
  double lo = 1e300, hi = 0;
  for (const auto& r : rows)
    for (const int64_t ns : {r.p50_ns, r.p99_ns}) {
      const double us = std::max(static_cast<double>(ns) / 1000.0, 0.1);
      lo = std::min(lo, us);
      hi = std::max(hi, us);
    }
  const double d0 = std::floor(std::log10(lo)), d1 = std::max(d0 + 1, std::ceil(std::log10(hi)));
  const auto px = [&](double us) {
    const double d = std::log10(std::max(us, std::pow(10.0, d0)));
    return kLabelW + (d - d0) / (d1 - d0) * plot_w;
  };
  std::string s = fmt::format(
      "<svg class=\"plot bars\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" role=\"img\">\n"
      "<title>{2}</title>\n<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n"
      "<text x=\"10\" y=\"18\" font-size=\"14\" font-family=\"sans-serif\" font-weight=\"bold\">{2}</text>\n"
      "<g font-size=\"11\" font-family=\"sans-serif\" fill=\"#333333\">\n"
      "<rect x=\"{3}\" y=\"28\" width=\"12\" height=\"10\" fill=\"#2e7be6\"/><text x=\"{4}\" "
      "y=\"37\">p50</text>\n"
      "<rect x=\"{5}\" y=\"28\" width=\"12\" height=\"10\" fill=\"#f2b27a\"/><text x=\"{6}\" "
      "y=\"37\">p99</text>\n"
      "<text x=\"{7}\" y=\"37\" fill=\"#666666\">one logarithmic scale, microseconds</text>\n",
      width, height, escape(title), kLabelW, kLabelW + 16, kLabelW + 50, kLabelW + 66, kLabelW + 100);
  // Decade grid lines with their labels, and the 2x and 5x marks between them.
  const double axis_y = kTopM + kRowH * static_cast<double>(rows.size());
  for (double d = d0; d <= d1 + 1e-9; d += 1) {
    for (const double m : {1.0, 2.0, 5.0}) {
      const double us = m * std::pow(10.0, d);
      if (std::log10(us) > d1 + 1e-9) break;
      const double x = px(us);
      s += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"{3}\"/>", x,
                       kTopM - 4, axis_y, m == 1.0 ? "#bbbbbb" : "#eeeeee");
      if (m == 1.0 || d1 - d0 <= 2)
        s += fmt::format("<text x=\"{:.1f}\" y=\"{}\" text-anchor=\"middle\">{}</text>", x, axis_y + 16,
                         format_tick(us));
      s += "\n";
    }
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">latency (\u00b5s, log scale)</text>\n",
                   kLabelW + plot_w / 2, axis_y + 32);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const double y = kTopM + kRowH * static_cast<double>(i);
    const double p50 = static_cast<double>(r.p50_ns) / 1000.0, p99 = static_cast<double>(r.p99_ns) / 1000.0;
    const double x0 = px(std::pow(10.0, d0));
    s += fmt::format("<text x=\"{}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", kLabelW - 8, y + 15,
                     escape(r.name));
    s += fmt::format(
        "<rect class=\"p99\" data-row=\"{0}\" data-us=\"{1:.3f}\" x=\"{2:.1f}\" y=\"{3:.1f}\" "
        "width=\"{4:.1f}\" "
        "height=\"16\" fill=\"#f2b27a\"/>\n",
        escape(r.name), p99, x0, y + 3, std::max(1.0, px(p99) - x0));
    s += fmt::format(
        "<rect class=\"p50\" data-row=\"{0}\" data-us=\"{1:.3f}\" x=\"{2:.1f}\" y=\"{3:.1f}\" "
        "width=\"{4:.1f}\" "
        "height=\"8\" fill=\"#2e7be6\"/>\n",
        escape(r.name), p50, x0, y + 7, std::max(1.0, px(p50) - x0));
    s += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\">{} / {}</text>\n", kLabelW + plot_w + 8, y + 15,
                     format_tick(p50), format_tick(p99));
  }
  s += fmt::format("<text x=\"{}\" y=\"{}\" fill=\"#666666\">p50 / p99 \u00b5s</text>\n",
                   kLabelW + plot_w + 8, kTopM - 8);
  s += "</g>\n</svg>\n";
  return s;
}

}  // namespace headtrack::profiling::svg
