/// @file svg_chart.h
/// @brief Minimal hand-written SVG line charts (panels side by side, linear or log axes), for the
///        quality histograms of `wellspaced check --plot` and the bench/bey plot.
#pragma once

#include <string>
#include <vector>

namespace wellspaced {

struct ChartSeries {
  std::string name;
  std::string color;  ///< an SVG colour, e.g. "#1f77b4"
  std::vector<double> x, y;
  bool steps = false;    ///< a histogram outline: y[i] spans [x[i], x[i + 1]] (x has one more entry)
  bool markers = false;  ///< a dot at each point
  bool dashed = false;
};

/// A vertical line across a panel, labelled.
struct ChartMarker {
  double x = 0;
  std::string label;
  std::string color;
};

struct Chart {
  std::string title, xLabel, yLabel;
  bool logX = false, logY = false;
  std::vector<ChartSeries> series;
  std::vector<ChartMarker> markers;
};

/// @brief An SVG document with the charts side by side under a title; axes span the data (and
/// markers), with ticks at 1-2-5 steps (linear) or at powers of ten (log).
std::string chartsSvg(const std::vector<Chart>& charts, const std::string& title);

}  // namespace wellspaced
