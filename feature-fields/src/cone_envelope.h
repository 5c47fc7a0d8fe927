/// @file cone_envelope.h
/// @brief Internal: the lower Lipschitz envelope of weighted sites, E(x) = min_i (h_i + alpha ||x - p_i||),
///        evaluated exactly by branch and bound over a kd-tree. Shared by the `samples` node (its
///        value) and the `hessian` node (its values at the lattice points).
#pragma once

#include <cstdint>
#include <vector>

#include "wellspaced/csg/vec.h"

namespace wellspaced::detail {

template <int D>
class ConeEnvelope {
 public:
  /// @param points the sites p_i (length units)
  /// @param heights h_i at the sites (length units), one per site
  /// @param slope alpha >= 0
  /// Sites that another site dominates (h_k + alpha ||p_j - p_k|| < h_j) never attain the
  /// minimum; callers may drop them beforehand, which only makes the search faster.
  ConeEnvelope(std::vector<Vec<D>> points, std::vector<double> heights, double slope);

  /// E(x), exactly (the minimum of the floating-point cone values).
  double value(const Vec<D>& x) const;
  /// min over the closed box of E = min_i (h_i + alpha dist(box, p_i)), exactly.
  double minimum(const AABB<D>& box) const;
  double slope() const { return slope_; }
  std::size_t sites() const { return points_.size(); }

 private:
  struct KdNode {
    AABB<D> box;         ///< bounding box of the node's sites
    double minHeight;    ///< smallest h_i of the node's sites
    std::uint32_t begin, end;  ///< its sites: points_[begin, end)
    std::uint32_t left, right; ///< children (0: a leaf; the root is node 0)
  };
  /// Build the subtree of the sites order[begin, end) (indices into points_, partitioned in
  /// place); returns its node index.
  std::uint32_t build(std::vector<std::uint32_t>& order, std::uint32_t begin, std::uint32_t end);
  /// The branch and bound, for a distance from the query to a box and to a point.
  template <class BoxDistance, class PointDistance>
  double search(const BoxDistance& boxDistance, const PointDistance& pointDistance) const;

  std::vector<Vec<D>> points_;
  std::vector<double> heights_;
  double slope_;
  std::vector<KdNode> nodes_;
};

}  // namespace wellspaced::detail
