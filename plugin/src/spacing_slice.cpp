/// @file spacing_slice.cpp
/// @brief Pictures of a spacing formula on a plane (`wellspaced field --slice`): the values on a
///        pixel grid over the domain's box, a viridis colour scale with a bar and tick labels, as
///        PNG (libpng, text in a built-in 5x7 font) or hand-written SVG.
#include <png.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "files.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

namespace {

using Rgb = std::array<std::uint8_t, 3>;

/// Viridis at nine evenly spaced points (matplotlib's table).
constexpr std::array<std::array<double, 3>, 9> kViridis = {{{0.267, 0.005, 0.329},
                                                            {0.283, 0.141, 0.458},
                                                            {0.254, 0.265, 0.530},
                                                            {0.207, 0.372, 0.553},
                                                            {0.164, 0.471, 0.558},
                                                            {0.128, 0.567, 0.551},
                                                            {0.135, 0.659, 0.518},
                                                            {0.267, 0.749, 0.441},
                                                            {0.993, 0.906, 0.144}}};

Rgb viridis(double t) {
  t = std::min(std::max(t, 0.0), 1.0) * (kViridis.size() - 1);
  const std::size_t i = std::min(std::size_t(t), kViridis.size() - 2);
  const double f = t - double(i);
  Rgb c;
  for (int k = 0; k < 3; ++k)
    c[k] = std::uint8_t(std::lround(255 * ((1 - f) * kViridis[i][k] + f * kViridis[i + 1][k])));
  return c;
}

/// Outside the domain: the colour washed towards light grey.
Rgb greyed(const Rgb& c) {
  Rgb g;
  for (int k = 0; k < 3; ++k) g[k] = std::uint8_t((c[k] + 3 * 225) / 4);
  return g;
}

/// The values on the plane and how they map to colours.
struct Slice {
  int width = 0, height = 0;      ///< pixels
  std::vector<double> values;     ///< row-major, row 0 at the top (the largest vertical coordinate)
  std::vector<bool> inside;       ///< pixel center inside the domain
  double lo = 0, hi = 0;          ///< the colour scale's range
  bool logarithmic = false;
  std::string title;

  double position(double v) const {  ///< where v sits on the scale, in [0, 1]
    if (!(hi > lo)) return 0.5;
    return logarithmic ? std::log(v / lo) / std::log(hi / lo) : (v - lo) / (hi - lo);
  }
  double valueAt(double t) const {  ///< the inverse of position
    return logarithmic ? lo * std::pow(hi / lo, t) : lo + t * (hi - lo);
  }
  Rgb colour(std::size_t pixel) const {
    const Rgb c = viridis(position(values[pixel]));
    return inside[pixel] ? c : greyed(c);
  }
};

template <int D>
Slice sampleSlice(const SceneGeometry<D>& geometry, const SliceOptions& o, int resolution, const std::string& file) {
  const AABB<D> box = geometry.domain->bounds();
  const int u = D == 2 ? 0 : (o.axis + 1) % 3, v = D == 2 ? 1 : (o.axis + 2) % 3;
  const int horizontal = std::min(u, v), vertical = std::max(u, v);
  const char* names = "xyz";
  Slice s;
  if constexpr (D == 3) {
    if (!(o.at >= box.lo[o.axis] && o.at <= box.hi[o.axis]))
      throw InputError(fmt::format("{}: the plane {}={} misses the domain's box, which spans [{}, {}] in {}", file,
                                   names[o.axis], o.at, box.lo[o.axis], box.hi[o.axis], names[o.axis]));
    s.title = fmt::format("spacing on {}={:.4g}", names[o.axis], o.at);
  } else {
    s.title = "spacing";
  }
  const double w = box.hi[horizontal] - box.lo[horizontal], h = box.hi[vertical] - box.lo[vertical];
  const double pixel = std::max(w, h) / resolution;
  s.width = std::max(1, int(std::lround(w / pixel)));
  s.height = std::max(1, int(std::lround(h / pixel)));
  s.values.resize(std::size_t(s.width) * s.height);
  std::vector<char> inside(s.values.size());
  tbb::parallel_for(tbb::blocked_range<int>(0, s.height), [&](const tbb::blocked_range<int>& rows) {
    for (int row = rows.begin(); row != rows.end(); ++row)
      for (int col = 0; col < s.width; ++col) {
        Vec<D> x;
        if constexpr (D == 3) x[o.axis] = o.at;
        x[horizontal] = box.lo[horizontal] + (col + 0.5) * w / s.width;
        x[vertical] = box.hi[vertical] - (row + 0.5) * h / s.height;
        const std::size_t i = std::size_t(row) * s.width + col;
        s.values[i] = geometry.spacing->value(x);
        inside[i] = geometry.domain->contains(x);
      }
  });
  s.inside.assign(inside.begin(), inside.end());
  const bool any = std::find(inside.begin(), inside.end(), 1) != inside.end();
  s.lo = std::numeric_limits<double>::infinity();
  s.hi = 0;
  for (std::size_t i = 0; i < s.values.size(); ++i)
    if (inside[i] || !any) {
      s.lo = std::min(s.lo, s.values[i]);
      s.hi = std::max(s.hi, s.values[i]);
    }
  s.logarithmic = s.hi > 4 * s.lo;
  if (s.logarithmic) s.title += ", log scale";
  return s;
}

/// Tick values of the colour bar, bottom to top.
std::vector<double> ticks(const Slice& s) {
  std::vector<double> t;
  for (int k = 0; k <= 4; ++k) t.push_back(s.valueAt(k / 4.0));
  return t;
}

std::string label(double v) { return fmt::format("{:.3g}", v); }

// ---------------------------------------------------------------------------------------------
// PNG.

/// 5x7 glyphs, one 5-bit row each (bit 4 leftmost), for the characters of titles and labels.
struct Glyph {
  char c;
  std::array<std::uint8_t, 7> rows;
};
constexpr Glyph kFont[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}}, {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}}, {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}},
    {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}}, {'a', {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F}},
    {'c', {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E}}, {'e', {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E}},
    {'g', {0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E}}, {'i', {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E}},
    {'l', {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'n', {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11}},
    {'o', {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E}}, {'p', {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10}},
    {'s', {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E}}, {'x', {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11}},
    {'y', {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E}}, {'z', {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F}},
};
constexpr int kGlyphScale = 2;                       ///< each font pixel is 2x2 image pixels
constexpr int kAdvance = 6 * kGlyphScale;            ///< glyph width plus one column of space
constexpr int kTextHeight = 7 * kGlyphScale;

class Canvas {
 public:
  Canvas(int width, int height) : width_(width), height_(height), rgb_(std::size_t(width) * height * 3, 255) {}
  void set(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    std::copy(c.begin(), c.end(), rgb_.begin() + (std::size_t(y) * width_ + x) * 3);
  }
  void fill(int x0, int y0, int w, int h, const Rgb& c) {
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) set(x, y, c);
  }
  /// Text with its top-left corner at (x, y); characters without a glyph are blank.
  void text(int x, int y, const std::string& s) {
    for (char ch : s) {
      for (const Glyph& g : kFont) {
        if (g.c != ch) continue;
        for (int r = 0; r < 7; ++r)
          for (int b = 0; b < 5; ++b)
            if ((g.rows[r] >> (4 - b)) & 1) fill(x + b * kGlyphScale, y + r * kGlyphScale, kGlyphScale, kGlyphScale, {0, 0, 0});
      }
      x += kAdvance;
    }
  }
  std::string png() const {
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    std::string out;
    if (!info || setjmp(png_jmpbuf(png))) {
      png_destroy_write_struct(&png, &info);
      throw InputError("cannot encode the PNG picture");
    }
    png_set_write_fn(
        png, &out,
        [](png_structp p, png_bytep data, png_size_t n) {
          static_cast<std::string*>(png_get_io_ptr(p))->append(reinterpret_cast<const char*>(data), n);
        },
        nullptr);
    png_set_IHDR(png, info, png_uint_32(width_), png_uint_32(height_), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < height_; ++y)
      png_write_row(png, const_cast<png_bytep>(rgb_.data() + std::size_t(y) * width_ * 3));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return out;
  }

 private:
  int width_, height_;
  std::vector<std::uint8_t> rgb_;
};

/// The layout shared by both formats (pixels).
struct Layout {
  static constexpr int margin = 10, barGap = 14, barWidth = 22, tickLength = 5, labelGap = 4;
  int mapX = margin, mapY = margin + kTextHeight + 8;
  int barX = 0, width = 0, height = 0;
  explicit Layout(const Slice& s) {
    barX = mapX + s.width + barGap;
    std::size_t longest = 0;
    for (double t : ticks(s)) longest = std::max(longest, label(t).size());
    width = std::max(barX + barWidth + tickLength + labelGap + int(longest) * kAdvance + margin,
                     margin + int(s.title.size()) * kAdvance + margin);
    height = mapY + std::max(s.height, 5 * kTextHeight) + margin;
  }
  int barHeight(const Slice& s) const { return std::max(s.height, 5 * kTextHeight); }
};

std::string renderPng(const Slice& s) {
  const Layout l(s);
  Canvas canvas(l.width, l.height);
  canvas.text(Layout::margin, Layout::margin, s.title);
  for (int row = 0; row < s.height; ++row)
    for (int col = 0; col < s.width; ++col) canvas.set(l.mapX + col, l.mapY + row, s.colour(std::size_t(row) * s.width + col));
  const int barHeight = l.barHeight(s);
  for (int y = 0; y < barHeight; ++y)
    canvas.fill(l.barX, l.mapY + y, Layout::barWidth, 1, viridis(1 - (y + 0.5) / barHeight));
  const std::vector<double> t = ticks(s);
  for (std::size_t k = 0; k < t.size(); ++k) {
    const int y = l.mapY + int(std::lround((1 - k / 4.0) * (barHeight - 1)));
    canvas.fill(l.barX + Layout::barWidth, y, Layout::tickLength, 1, {0, 0, 0});
    const int top = std::min(std::max(y - kTextHeight / 2, l.mapY), l.mapY + barHeight - kTextHeight);
    canvas.text(l.barX + Layout::barWidth + Layout::tickLength + Layout::labelGap, top, label(t[k]));
  }
  return canvas.png();
}

// ---------------------------------------------------------------------------------------------
// SVG.

std::string hex(const Rgb& c) { return fmt::format("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]); }

std::string renderSvg(const Slice& s) {
  const Layout l(s);
  fmt::memory_buffer out;
  auto put = [&](auto&&... args) { fmt::format_to(std::back_inserter(out), std::forward<decltype(args)>(args)...); };
  put("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" "
      "font-family=\"sans-serif\" font-size=\"{}\">\n",
      l.width, l.height, l.width, l.height, kTextHeight);
  put("<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n");
  put("<text x=\"{}\" y=\"{}\">{}</text>\n", Layout::margin, Layout::margin + kTextHeight - 2, s.title);
  put("<g shape-rendering=\"crispEdges\">\n");
  for (int row = 0; row < s.height; ++row) {
    int col = 0;
    while (col < s.width) {  // one rect per run of equal colour
      const Rgb c = s.colour(std::size_t(row) * s.width + col);
      int end = col + 1;
      while (end < s.width && s.colour(std::size_t(row) * s.width + end) == c) ++end;
      put("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"1\" fill=\"{}\"/>\n", l.mapX + col, l.mapY + row, end - col, hex(c));
      col = end;
    }
  }
  put("</g>\n<defs><linearGradient id=\"bar\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n");
  for (std::size_t k = 0; k < kViridis.size(); ++k) {
    const double t = double(k) / (kViridis.size() - 1);
    put("<stop offset=\"{:.4f}\" stop-color=\"{}\"/>\n", t, hex(viridis(t)));
  }
  put("</linearGradient></defs>\n");
  const int barHeight = l.barHeight(s);
  put("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"url(#bar)\"/>\n", l.barX, l.mapY, Layout::barWidth,
      barHeight);
  const std::vector<double> t = ticks(s);
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double y = l.mapY + (1 - k / 4.0) * (barHeight - 1);
    put("<line x1=\"{}\" y1=\"{:.1f}\" x2=\"{}\" y2=\"{:.1f}\" stroke=\"#000000\"/>\n", l.barX + Layout::barWidth, y,
        l.barX + Layout::barWidth + Layout::tickLength, y);
    put("<text x=\"{}\" y=\"{:.1f}\" dominant-baseline=\"middle\">{}</text>\n",
        l.barX + Layout::barWidth + Layout::tickLength + Layout::labelGap, y, label(t[k]));
  }
  put("</svg>\n");
  return fmt::to_string(out);
}

}  // namespace

void writeSpacingSlice(const Scene& scene, const SliceOptions& options, const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext != "png" && ext != "svg")
    throw InputError(path + ": expected a picture name ending in .png or .svg, got \"." + ext + "\"");
  if (options.axis < 0 || options.axis > 2 || (scene.dimension == 2 && options.axis != 2))
    throw InputError(scene.file + ": the slice axis must be x, y or z (z only, for a 2D scene)");
  const int resolution = options.resolution > 0 ? options.resolution : ext == "png" ? 512 : 160;
  const Slice s = scene.dimension == 3 ? sampleSlice<3>(scene.geometry3, options, resolution, scene.file)
                                       : sampleSlice<2>(scene.geometry2, options, resolution, scene.file);
  writeFileAtomically(path, ext == "png" ? renderPng(s) : renderSvg(s));
}

}  // namespace wellspaced
