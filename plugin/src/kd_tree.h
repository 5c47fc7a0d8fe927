/// @file kd_tree.h
/// @brief Internal: a static kd-tree over 3D points for nearest-point and ball queries
///        (O(n log n) to build, O(log n) expected per nearest query).
#pragma once

#include <tbb/parallel_invoke.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

namespace wellspaced {

class KdTree {
 public:
  using Point = std::array<double, 3>;

  /// @param points indexed as given; the tree keeps its own reordered copy
  explicit KdTree(const std::vector<Point>& points)
      : order_(points.size()), points_(points.size()), axis_(points.size()) {
    std::iota(order_.begin(), order_.end(), 0);
    build(points, 0, points.size());
    for (std::size_t i = 0; i < order_.size(); ++i) points_[i] = points[order_[i]];
  }

  std::size_t size() const { return points_.size(); }

  /// The nearest point to x: its input index and distance (-1 and infinity when empty).
  std::pair<int, double> nearest(const Point& x) const {
    Nearest best{-1, std::numeric_limits<double>::infinity()};
    nearestIn(0, points_.size(), x, best);
    return {best.index, std::sqrt(best.squared)};
  }

  /// Calls visit(index, distance) for every point at distance <= radius from x, in no particular
  /// order, until visit returns false. @return false if a visit stopped the search
  template <class Visit>
  bool forEachWithin(const Point& x, double radius, Visit&& visit) const {
    return within(0, points_.size(), x, radius, radius * radius, visit);
  }

 private:
  static constexpr std::size_t kLeaf = 8;
  struct Nearest {
    int index;
    double squared;
  };

  static double squaredDistance(const Point& a, const Point& b) {
    const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
  }

  /// Node [lo, hi) of order_: the median along the axis of largest spread sits at
  /// mid = (lo + hi) / 2, smaller coordinates before it, larger after.
  void build(const std::vector<Point>& points, std::size_t lo, std::size_t hi) {
    if (hi - lo <= kLeaf) return;
    Point min = points[order_[lo]], max = min;
    for (std::size_t i = lo; i < hi; ++i)
      for (int k = 0; k < 3; ++k) {
        min[k] = std::min(min[k], points[order_[i]][k]);
        max[k] = std::max(max[k], points[order_[i]][k]);
      }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (max[k] - min[k] > max[axis] - min[axis]) axis = k;
    const std::size_t mid = (lo + hi) / 2;
    std::nth_element(order_.begin() + lo, order_.begin() + mid, order_.begin() + hi,
                     [&](int a, int b) { return points[a][axis] < points[b][axis]; });
    axis_[mid] = static_cast<unsigned char>(axis);
    if (hi - lo > 1 << 14) {
      tbb::parallel_invoke([&] { build(points, lo, mid); }, [&] { build(points, mid + 1, hi); });
    } else {
      build(points, lo, mid);
      build(points, mid + 1, hi);
    }
  }

  void nearestIn(std::size_t lo, std::size_t hi, const Point& x, Nearest& best) const {
    if (hi - lo <= kLeaf) {
      for (std::size_t i = lo; i < hi; ++i)
        if (const double d = squaredDistance(points_[i], x); d < best.squared) best = {order_[i], d};
      return;
    }
    const std::size_t mid = (lo + hi) / 2;
    if (const double d = squaredDistance(points_[mid], x); d < best.squared) best = {order_[mid], d};
    const double offset = x[axis_[mid]] - points_[mid][axis_[mid]];
    if (offset < 0) {
      nearestIn(lo, mid, x, best);
      if (offset * offset < best.squared) nearestIn(mid + 1, hi, x, best);
    } else {
      nearestIn(mid + 1, hi, x, best);
      if (offset * offset < best.squared) nearestIn(lo, mid, x, best);
    }
  }

  template <class Visit>
  bool within(std::size_t lo, std::size_t hi, const Point& x, double radius, double squared, Visit& visit) const {
    if (hi - lo <= kLeaf) {
      for (std::size_t i = lo; i < hi; ++i)
        if (const double d = squaredDistance(points_[i], x); d <= squared && !visit(order_[i], std::sqrt(d)))
          return false;
      return true;
    }
    const std::size_t mid = (lo + hi) / 2;
    if (const double d = squaredDistance(points_[mid], x); d <= squared && !visit(order_[mid], std::sqrt(d)))
      return false;
    // The side holding x first, so that searches stopping at the first find stop early.
    const double offset = x[axis_[mid]] - points_[mid][axis_[mid]];
    if (offset < 0)
      return within(lo, mid, x, radius, squared, visit) &&
             (offset < -radius || within(mid + 1, hi, x, radius, squared, visit));
    return within(mid + 1, hi, x, radius, squared, visit) &&
           (offset > radius || within(lo, mid, x, radius, squared, visit));
  }

  std::vector<int> order_;           ///< input index of each tree position
  std::vector<Point> points_;        ///< points in tree order
  std::vector<unsigned char> axis_;  ///< split axis of the node whose median sits at this position
};

}  // namespace wellspaced
