/// @file svg_chart.cpp
/// @brief The SVG line charts of svg_chart.h.
#include "wellspaced/svg_chart.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace wellspaced {

namespace {

constexpr double kPanelWidth = 460, kPlotHeight = 260;
constexpr double kLeft = 64, kRight = 24, kBottom = 48;  // plot-area margins in a panel
constexpr double kTitleHeight = 34, kLegendLine = 14;

/// Above a chart's plot area: its title, then one legend line per series.
double topMargin(const Chart& chart) { return 34 + kLegendLine * double(chart.series.size()); }

std::string escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '&')
      out += "&amp;";
    else if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '"')
      out += "&quot;";
    else
      out += c;
  }
  return out;
}

/// One axis: the data range and its mapping to pixels.
struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double pixelLo = 0, pixelHi = 1;

  double value(double v) const { return log ? std::log10(v) : v; }
  double pixel(double v) const {
    return pixelLo + (value(v) - value(lo)) / (value(hi) - value(lo)) * (pixelHi - pixelLo);
  }

  /// Ticks: powers of ten for log axes (with 2 and 5 times them over less than two decades), 1-2-5
  /// steps (about 6 ticks) for linear ones.
  std::vector<double> ticks() const {
    std::vector<double> t;
    if (log) {
      const bool fine = std::log10(hi / lo) < 2;
      for (double p = std::floor(std::log10(lo)); p <= std::ceil(std::log10(hi)); ++p)
        for (double m : {1.0, 2.0, 5.0})
          if (const double v = m * std::pow(10.0, p); (m == 1 || fine) && v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9))
            t.push_back(v);
      return t;
    }
    const double raw = (hi - lo) / 6, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    const double step = magnitude * (raw / magnitude < 1.5   ? 1
                                     : raw / magnitude < 3.5 ? 2
                                     : raw / magnitude < 7.5 ? 5
                                                             : 10);
    for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
      t.push_back(std::abs(v) < step * 1e-9 ? 0 : v);
    return t;
  }
};

/// The range of the values (positive ones only on a log axis), padded a little on linear axes.
Axis axisOver(const std::vector<double>& values, bool log, bool fromZero) {
  Axis a;
  a.log = log;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v) && (!log || v > 0)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(lo <= hi)) lo = log ? 1 : 0, hi = log ? 10 : 1;
  if (log) {
    // A sixth of a decade beyond the data, or a decade around a single value.
    const double pad = hi > lo ? std::pow(hi / lo, 1.0 / 12) : std::sqrt(10.0);
    a.lo = lo / pad;
    a.hi = hi * pad;
  } else {
    if (fromZero) lo = std::min(lo, 0.0);
    const double pad = hi > lo ? 0.05 * (hi - lo) : 1;
    a.lo = fromZero && lo == 0 ? 0 : lo - pad;
    a.hi = hi + pad;
  }
  return a;
}

std::string tickLabel(double v) { return fmt::format("{:g}", v); }

void drawChart(std::string& svg, const Chart& chart, double originX, double originY) {
  std::vector<double> xs, ys;
  for (const auto& s : chart.series) {
    xs.insert(xs.end(), s.x.begin(), s.x.end());
    ys.insert(ys.end(), s.y.begin(), s.y.end());
  }
  for (const auto& m : chart.markers) xs.push_back(m.x);
  Axis x = axisOver(xs, chart.logX, false), y = axisOver(ys, chart.logY, true);
  x.pixelLo = originX + kLeft;
  x.pixelHi = originX + kPanelWidth - kRight;
  y.pixelHi = originY + topMargin(chart);
  y.pixelLo = y.pixelHi + kPlotHeight;
  auto clampY = [&](double v) { return chart.logY && !(v > 0) ? y.lo : std::min(std::max(v, y.lo), y.hi); };

  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"14\" text-anchor=\"middle\">{}</text>\n",
                     originX + kPanelWidth / 2, originY + 20, escaped(chart.title));
  svg += fmt::format(
      "<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#444\"/>\n", x.pixelLo,
      y.pixelHi, x.pixelHi - x.pixelLo, y.pixelLo - y.pixelHi);
  for (double t : x.ticks()) {
    const double px = x.pixel(t);
    svg += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>"
        "<text x=\"{0:.1f}\" y=\"{3:.1f}\" font-size=\"11\" text-anchor=\"middle\">{4}</text>\n",
        px, y.pixelLo, y.pixelHi, y.pixelLo + 14, tickLabel(t));
  }
  for (double t : y.ticks()) {
    const double py = y.pixel(t);
    svg += fmt::format(
        "<line x1=\"{1:.1f}\" y1=\"{0:.1f}\" x2=\"{2:.1f}\" y2=\"{0:.1f}\" stroke=\"#ddd\"/>"
        "<text x=\"{3:.1f}\" y=\"{4:.1f}\" font-size=\"11\" text-anchor=\"end\">{5}</text>\n",
        py, x.pixelLo, x.pixelHi, x.pixelLo - 4, py + 4, tickLabel(t));
  }
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" font-size=\"12\" text-anchor=\"middle\">{}</text>\n",
                     (x.pixelLo + x.pixelHi) / 2, y.pixelLo + 34, escaped(chart.xLabel));
  svg += fmt::format(
      "<text transform=\"translate({:.1f},{:.1f}) rotate(-90)\" font-size=\"12\" "
      "text-anchor=\"middle\">{}</text>\n",
      originX + 16, (y.pixelLo + y.pixelHi) / 2, escaped(chart.yLabel));
  for (const auto& m : chart.markers) {
    const double px = x.pixel(m.x);
    svg += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\" "
        "stroke-dasharray=\"5,3\"/><text x=\"{4:.1f}\" y=\"{5:.1f}\" font-size=\"10\" fill=\"{3}\" "
        "transform=\"rotate(-90 {4:.1f} {5:.1f})\" text-anchor=\"end\">{6}</text>\n",
        px, y.pixelLo, y.pixelHi, m.color, px - 3, y.pixelHi + 4, escaped(m.label));
  }
  double legendY = originY + 38;  // below the title, above the plot area
  for (const auto& s : chart.series) {
    std::string points;
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || (chart.logX && !(s.x[i] > 0))) continue;
      if (s.steps) {
        points += fmt::format("{:.1f},{:.1f} {:.1f},{:.1f} ", x.pixel(s.x[i]), y.pixel(clampY(s.y[i])),
                              x.pixel(s.x[i + 1]), y.pixel(clampY(s.y[i])));
      } else {
        points += fmt::format("{:.1f},{:.1f} ", x.pixel(s.x[i]), y.pixel(clampY(s.y[i])));
      }
    }
    const char* dash = s.dashed ? " stroke-dasharray=\"5,3\"" : "";
    svg += fmt::format("<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"{} points=\"{}\"/>\n", s.color, dash,
                       points);
    if (s.markers)
      for (std::size_t i = 0; i < s.y.size(); ++i)
        svg += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n", x.pixel(s.x[i]),
                           y.pixel(clampY(s.y[i])), s.color);
    svg += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-width=\"3\"{7}/>"
        "<text x=\"{4:.1f}\" y=\"{5:.1f}\" font-size=\"11\">{6}</text>\n",
        x.pixelLo + 8, legendY, x.pixelLo + 26, s.color, x.pixelLo + 30, legendY + 4, escaped(s.name), dash);
    legendY += kLegendLine;
  }
}

}  // namespace

std::string chartsSvg(const std::vector<Chart>& charts, const std::string& title) {
  double top = 0;
  for (const auto& c : charts) top = std::max(top, topMargin(c));
  const double width = kPanelWidth * double(std::max<std::size_t>(1, charts.size()));
  const double height = kTitleHeight + top + kPlotHeight + kBottom;
  std::string svg = fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" viewBox=\"0 0 {0:.0f} {1:.0f}\" "
      "font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
      "<text x=\"{2:.1f}\" y=\"22\" font-size=\"16\" text-anchor=\"middle\">{3}</text>\n",
      width, height, width / 2, escaped(title));
  // Panels share the plot areas' height and top edge, whatever their legends.
  for (std::size_t i = 0; i < charts.size(); ++i)
    drawChart(svg, charts[i], kPanelWidth * double(i), kTitleHeight + top - topMargin(charts[i]));
  svg += "</svg>\n";
  return svg;
}

}  // namespace wellspaced
