/// @file node_support.h
/// @brief Internal: what the spacing nodes of the translation units of feature-fields share: the
///        rounding slack of box bounds, number formatting for describe(), and the base of the
///        nodes without a boundary term.
#pragma once

#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include "wellspaced/fields/spacing_field.h"

namespace wellspaced::detail {

/// Relative rounding slack applied to bounds so that lo <= value(x) <= hi also holds in floating
/// point (see spacing_field.cpp).
constexpr double kSlack = 1e-12;

/// A number as describe() prints it (%g).
inline std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// A vector as describe() prints it, e.g. "[0.5, 1, 0]".
template <int D>
std::string vec(const Vec<D>& v) {
  std::string s = "[";
  for (int i = 0; i < D; ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

/// Nodes without a boundary term share these answers.
template <int D>
class LeafNode : public SpacingField<D> {
 public:
  double boundaryReach(const AABB<D>&, double) const override { return 0; }
  void bindBoundary(const std::shared_ptr<const BoundaryDistance<D>>&) override {}
  bool usesBoundary() const override { return false; }
  double boundaryResolution(double) const override { return std::numeric_limits<double>::infinity(); }
};

}  // namespace wellspaced::detail
