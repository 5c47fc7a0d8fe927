/// @file csg_tree.h
/// @brief Constructive solid geometry of boxes and spheres (union, intersection, difference) with
///        exact membership and a conservative signed distance.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "wellspaced/csg/vec.h"

namespace wellspaced {

enum class CsgOp { Box, Sphere, Union, Intersection, Difference };

/// Where a box lies relative to the domain, as decided by the conservative signed distance.
enum class BoxClass { Inside, Outside, Boundary };

/// One node of a CSG expression. Primitives (Box, Sphere) carry geometry; operators carry children.
template <int D>
struct CsgNode {
  CsgOp op = CsgOp::Box;
  AABB<D> box;          ///< Box: the solid box [lo, hi]
  Vec<D> center;        ///< Sphere: center
  double radius = 0;    ///< Sphere: radius (> 0)
  int primitiveId = -1; ///< primitives: index in depth-first order, the id reported for surfaces
  std::string path;     ///< JSON path of the node in its scene file, for messages
  std::vector<CsgNode> children;
};

/// A CSG domain. Membership is exact (the sign of min/max combinations of the primitives' exact
/// signed distances is exact); the magnitude of signedBound() is a lower bound of the true
/// distance to the boundary and the function is 1-Lipschitz, which makes box classification sound.
template <int D>
class CsgDomain {
 public:
  /// @param root the expression; primitive ids are assigned here in depth-first order.
  explicit CsgDomain(CsgNode<D> root);

  const CsgNode<D>& root() const { return root_; }
  /// Primitives in depth-first order (index = primitiveId).
  const std::vector<const CsgNode<D>*>& primitives() const { return primitives_; }

  /// Conservative signed distance: negative inside, positive outside, 0 on the boundary;
  /// |signedBound(x)| <= dist(x, boundary) and signedBound is 1-Lipschitz.
  double signedBound(const Vec<D>& x) const;
  /// Points signedBounds takes at a time.
  static constexpr int kBatch = 8;
  using Batch = std::array<Vec<D>, kBatch>;
  /// @brief signedBound at kBatch points, the same values: the expression's tree is walked once
  /// for them all (the analytic band evaluates it at every voxel of its blocks, a row at a time).
  /// @param[in] x the points
  /// @param[out] out out[i] = signedBound(x[i])
  void signedBounds(const Batch& x, std::array<double, kBatch>& out) const;
  /// The primitive (its primitiveId) whose signed distance signedBound(x) passes through the
  /// min/max expression: near the boundary, the primitive whose surface bounds the domain there.
  int decidingPrimitive(const Vec<D>& x) const;
  /// Closed membership: signedBound(x) <= 0, the same answer for every x of finite coordinates,
  /// found with fewer primitives' values (a subtrahend only inside its minuend).
  bool contains(const Vec<D>& x) const;
  /// Inside / Outside when the whole closed box is provably so, Boundary otherwise.
  BoxClass classify(const AABB<D>& box) const;
  /// A box that contains the domain (tight for the primitives, conservative under the operators).
  /// Empty when the CSG is provably empty.
  const AABB<D>& bounds() const { return bounds_; }
  /// Sum of the primitives' surface measures (area in 3D, perimeter in 2D): an upper bound of
  /// the measure of the domain's boundary.
  double boundaryMeasureBound() const;
  /// Whether signedBound is the exact signed distance inside the domain: -signedBound(x) =
  /// dist(x, boundary) for every x in it. True when the expression's complement is a union of
  /// primitives and complements of primitives, where the distances' min is exact: intersections
  /// and differences of such expressions whose subtrahends are unions of primitives (a box minus
  /// spheres, the intersection of boxes), since dist(x, A u B) = min(dist(x, A), dist(x, B)).
  /// Unions in the minuend are not: the distance to the intersection of complements exceeds the
  /// max of the distances near concave creases.
  bool exactInside() const { return exactInside_; }

 private:
  CsgNode<D> root_;
  std::vector<const CsgNode<D>*> primitives_;
  AABB<D> bounds_;
  bool exactInside_ = false;
};

/// Exact signed distance of a single primitive (box or sphere).
template <int D>
double primitiveSignedDistance(const CsgNode<D>& primitive, const Vec<D>& x);

}  // namespace wellspaced
