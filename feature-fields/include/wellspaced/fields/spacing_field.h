/// @file spacing_field.h
/// @brief Constructive feature geometry (CFG): spacing fields ls(x) built from basic feature
///        functions max(mu, alpha * dist(x, Gamma)) super-imposed by min and scaled, each with
///        sound bounds over boxes and a sound local Lipschitz constant.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "wellspaced/csg/boundary_distance.h"
#include "wellspaced/csg/vec.h"

namespace wellspaced {

struct FeatureSizeLattice;  // wellspaced/csg/voxelize.h: the domain's local feature size estimate

/// A closed interval [lo, hi] of spacing values.
struct Interval {
  double lo = 0;
  double hi = 0;
};

template <int D>
class SpacingField;

/// A field over a box: its bounds there, and a field equal to it at every point of the box.
template <int D>
struct FieldOverBox {
  Interval bounds;
  const SpacingField<D>* field = nullptr;
};

/// A spacing field: a positive length at every point. All methods are thread-safe (const).
template <int D>
class SpacingField {
 public:
  virtual ~SpacingField() = default;

  /// The spacing at x (length units, > 0).
  virtual double value(const Vec<D>& x) const = 0;
  /// @brief value() at n points, to the bit: out[i] = value(x[i]). The default calls value();
  /// a term can do the points in one pass (the filter draws a leaf's candidates at a time).
  /// @param[in] x n points; @param[out] out n values
  virtual void values(const Vec<D>* x, std::size_t n, double* out) const {
    for (std::size_t i = 0; i < n; ++i) out[i] = value(x[i]);
  }
  /// Sound bounds of value() over the closed box: lo <= value(x) <= hi for every x in box.
  virtual Interval bounds(const AABB<D>& box) const = 0;
  /// @brief bounds(box), and the part of the formula that decides value() over the closed box:
  /// a field whose value() equals this one's, to the bit, at every point of the box (under
  /// `min`, the one term whose lower bound is below the others' upper bounds, when there is
  /// one). It lives as long as this field. The default: bounds(box) and this field.
  virtual FieldOverBox<D> overBox(const AABB<D>& box) const { return {bounds(box), this}; }
  /// Sound Lipschitz constant of value() restricted to the closed box. Under `min`, a child that
  /// provably never attains the minimum in the box does not count.
  virtual double lipschitz(const AABB<D>& box) const = 0;
  /// The largest distance to the domain boundary at which some `boundary` or `feature_size` term
  /// of this field can decide value() at a point of box, when values above `cap` cannot matter to
  /// the caller (infinity: no cap). 0 when there is no such term. This sizes the grids' bands.
  virtual double boundaryReach(const AABB<D>& box, double cap) const = 0;
  /// Give every `boundary` term its distance source (before any evaluation).
  virtual void bindBoundary(const std::shared_ptr<const BoundaryDistance<D>>& distance) = 0;
  /// Whether the formula contains a `boundary` term.
  virtual bool usesBoundary() const = 0;
  /// The finest resolution the `boundary` terms ask of the distance grid: the smallest, over the
  /// terms, of size / min(1, grading), with size and grading times `factor` and the scale factors
  /// above the term; infinity if none. A distance error e moves a term by grading * e, so a grid
  /// whose error is a fixed fraction of this moves every term by at most that fraction of its
  /// size (gradings of 1 or more are taken as 1: no finer grid than for grading 1). Used to
  /// choose the default voxel size.
  virtual double boundaryResolution(double factor) const = 0;
  /// Whether the formula contains a `feature_size` term: it then needs bindFeatureSize before
  /// evaluation, and its spacing follows the domain's local feature size. (The three feature-size
  /// methods default to a formula without such a term; `min` and `scale` forward them.)
  virtual bool usesFeatureSize() const { return false; }
  /// Give every `feature_size` term the domain's local feature size estimate (before any
  /// evaluation); each term derives its own graded grid from it.
  virtual void bindFeatureSize(const std::shared_ptr<const FeatureSizeLattice>& lfs) { (void)lfs; }
  /// Smallest size / fraction among the `feature_size` terms: the local feature size below which
  /// a term is at its size (scale factors above scale both, so they do not change it); infinity
  /// if none. Used to choose the default voxel size.
  virtual double featureSizeFloor() const { return std::numeric_limits<double>::infinity(); }
  /// A one-line human-readable form, e.g. "min(constant 0.05, point(size 0.002, grading 0.3))".
  virtual std::string describe() const = 0;
};

template <int D>
using FieldPtr = std::unique_ptr<SpacingField<D>>;

/// `constant`: h everywhere. @throw std::invalid_argument unless h > 0 and finite.
template <int D>
FieldPtr<D> makeConstantField(double h);

/// `point`: max(size, grading * ||x - at||).
template <int D>
FieldPtr<D> makePointFeature(const Vec<D>& at, double size, double grading);

/// `segment`: max(size, grading * dist(x, [from, to])).
template <int D>
FieldPtr<D> makeSegmentFeature(const Vec<D>& from, const Vec<D>& to, double size, double grading);

/// `sphere`: max(size, grading * | ||x - center|| - radius |) (distance to the sphere's surface).
template <int D>
FieldPtr<D> makeSphereFeature(const Vec<D>& center, double radius, double size, double grading);

/// `box`: max(size, grading * dist(x, solid box)).
template <int D>
FieldPtr<D> makeBoxFeature(const AABB<D>& box, double size, double grading);

/// `triangle`: max(size, grading * dist(x, triangle)); in 3D the triangle is a surface patch,
/// in 2D a solid triangle.
template <int D>
FieldPtr<D> makeTriangleFeature(const std::array<Vec<D>, 3>& vertices, double size, double grading);

/// `tetrahedron` (3D only): max(size, grading * dist(x, solid tetrahedron)).
FieldPtr<3> makeTetrahedronFeature(const std::array<Vec<3>, 4>& vertices, double size,
                                   double grading);

/// `boundary`: max(size, grading * dist(x, boundary)), the distance bound later by bindBoundary.
/// value() throws std::logic_error before bindBoundary; bounds() and lipschitz() stay sound
/// without it ([size, infinity) and grading).
template <int D>
FieldPtr<D> makeBoundaryFeature(double size, double grading);

/// @brief `feature_size` (3D): the domain's local feature size as a basic feature,
/// max(size, lfs^(x)), where lfs^ is the lower grading-Lipschitz envelope of fraction * lfs:
/// lfs^(x) = min_y (fraction * lfs(y) + grading * |x - y|), with lfs the estimate of
/// estimateFeatureSize (lfs = distance to the boundary + distance to the medial axis: t/2 across a
/// slab of thickness t, R in a ball of radius R), bound later by bindFeatureSize.
///
/// Computed on the lattice of the estimate: the envelope by chamfer sweeps (26 neighbours, path
/// lengths h, h sqrt 2, h sqrt 3; a path is no shorter than the segment, so it is never below the
/// exact envelope), clamped to min(fraction, grading) *
/// reach (so that beyond the band, where lfs >= reach, the value stays continuous), then
/// interpolated trilinearly. Points outside the domain carry no estimate and take the envelope's
/// value from those inside.
///
/// Error: the estimate's (about a voxel of lfs, see estimateFeatureSize) times fraction, plus the
/// interpolation's. Lipschitz: neighbouring lattice values differ by at most grading * h, so the
/// interpolant's gradient is at most sqrt(3) grading (at an envelope's apex; about grading where
/// it is smooth). lipschitz(box) is the exact largest gradient norm of the interpolant over the
/// cells the box meets, and bounds(box) their smallest and largest lattice values (per cell for
/// small boxes, per 8^3 blocks and coarser levels for large ones): both sound for the function
/// evaluated, including where the band meets the rest of space.
///
/// Before bindFeatureSize value() throws std::logic_error, bounds() is [size, infinity) and
/// lipschitz() infinity. boundaryReach(box, cap) = cap / min(fraction, grading): the value is at
/// least min(fraction, grading) * dist(x, boundary) (lfs >= dist, and the envelope keeps that).
/// @param size mu > 0 (length units); @param fraction k in (0, 1]; @param grading >= 0
/// @throw std::invalid_argument for other values
FieldPtr<3> makeFeatureSizeField(double size, double fraction, double grading);

/// `plummer`: ls(r) = a N^(-1/3) (4 pi / 3)^(1/3) (1 + (r/a)^2)^(5/6), r = ||x - center||.
/// @param stars N > 0; @param scale a > 0 (the Plummer radius)
template <int D>
FieldPtr<D> makePlummerField(const Vec<D>& center, double stars, double scale);

/// `min`: the smallest child value (super-imposition). @throw std::invalid_argument if empty.
template <int D>
FieldPtr<D> makeMinField(std::vector<FieldPtr<D>> children);

/// `scale`: by * child. @throw std::invalid_argument unless by > 0 and finite.
template <int D>
FieldPtr<D> makeScaleField(double by, FieldPtr<D> child);

/// Plummer spacing ls(r) and its derivative, for a star count N and Plummer radius a.
/// d/dr ls = N^(-1/3) (4 pi / 3)^(1/3) (5/3) (r/a) (1 + (r/a)^2)^(-1/6): the paper's constant
/// 40 pi^(1/3) / 18 is a slip (the correct one is (5/3)(4 pi / 3)^(1/3) ~ 2.6867).
double plummerSpacing(double r, double stars, double scale);
double plummerSpacingDerivative(double r, double stars, double scale);

/// The result of bounding a formula's Lipschitz constant over a region.
struct LipschitzBound {
  double alpha = 0;        ///< sound upper bound of the Lipschitz constant over the region
  int boxesExamined = 0;   ///< boxes of the adaptive subdivision that were evaluated
  std::string method;      ///< how it was bounded, for the report
};

/// @brief Bound the Lipschitz constant of a field over a (convex) box by adaptive subdivision:
/// the maximum of the local bounds over a cover of the box, refining the boxes whose local
/// bound exceeds the best found so far. Sound because a function that is L-Lipschitz on every
/// box of a cover of a convex region is L-Lipschitz on the region.
/// @param field the formula
/// @param region a convex region, usually the domain's bounding box
/// @param maxDepth subdivision depth limit (each level halves the boxes)
template <int D>
LipschitzBound boundLipschitz(const SpacingField<D>& field, const AABB<D>& region, int maxDepth = 8);

}  // namespace wellspaced
