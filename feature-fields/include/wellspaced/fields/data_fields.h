/// @file data_fields.h
/// @brief Spacing from data (the paper's Section 2.1): the `hessian` node, h = c / sqrt|lambda|
///        of the Hessian of a scalar u, and the `samples` node, spacing values at scattered
///        points; both made Lipschitz by the lower Lipschitz envelope
///        h^(x) = min_y (h(y) + grading * ||x - y||), the largest grading-Lipschitz function
///        below h.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {

/// Samples of a scalar on a regular lattice: values[index(i)] is the value at
/// origin + spacing * i, for i[k] in [0, dims[k]), the first coordinate varying fastest.
template <int D>
struct ScalarLattice {
  Vec<D> origin{};            ///< the lattice point i = 0 (length units)
  double spacing = 0;         ///< distance between neighbouring points (length units), > 0
  std::array<int, D> dims{};  ///< points per axis
  std::vector<double> values;

  std::size_t size() const {
    std::size_t n = 1;
    for (int k = 0; k < D; ++k) n *= std::size_t(dims[k]);
    return n;
  }
  std::size_t index(const std::array<int, D>& i) const {
    std::size_t r = 0;
    for (int k = D - 1; k >= 0; --k) r = r * std::size_t(dims[k]) + std::size_t(i[k]);
    return r;
  }
  Vec<D> point(const std::array<int, D>& i) const {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = origin[k] + spacing * i[k];
    return x;
  }
};

/// The largest lattice the data nodes build or read (points), so a scene cannot ask for more
/// memory than a workstation has by a typo in `resolution`.
constexpr std::uint64_t kMaxLatticePoints = 1ull << 26;

/// @brief Evaluate an expression in x, y (and z in 3D) at the points of a lattice that covers
/// the region with `resolution` intervals along its longest side, plus one point of margin on
/// every side (the Hessian by central differences needs it). The expression is parsed once by
/// muparser (operators + - * / ^, functions sin, exp, sqrt, ..., constants _pi, _e).
/// @param expression the formula of u
/// @param region the box the spacing must cover (usually the domain's bounding box)
/// @param resolution intervals along the region's longest side, >= 2
/// @throw std::invalid_argument "expected an expression in x, y, z, got "..." (muparser's
///        message)" for a bad expression; if u is not finite at a lattice point (naming it), if
///        resolution < 2, or if the lattice would exceed kMaxLatticePoints
template <int D>
ScalarLattice<D> sampleExpression(const std::string& expression, const AABB<D>& region, int resolution);

/// @brief Read a scalar grid (float or double) of an OpenVDB file as a dense lattice over the
/// bounding box of its active voxels; inactive voxels inside it read the grid's background.
/// The grid's transform must be a uniform scale and a translation.
/// @param path the .vdb file
/// @param gridName the grid to read; empty: the first scalar grid of the file
/// @throw InputError naming the file for unreadable files, missing or non-scalar grids, other
///        transforms, grids with fewer than 4 voxels along an axis or over kMaxLatticePoints
ScalarLattice<3> readVdbScalarGrid(const std::string& path, const std::string& gridName);

/// @brief Write a lattice as a double grid of an OpenVDB file (every point an active voxel,
/// voxel size = spacing, voxel i at origin + spacing * i): how data is brought to the `hessian`
/// node's `file`. @throw InputError if the file cannot be written
void writeVdbScalarGrid(const ScalarLattice<3>& lattice, const std::string& path, const std::string& gridName);

struct HessianSpacing {
  double c = 1;         ///< h = c / sqrt(|lambda|max), > 0 (units: length times sqrt(u units))
  double hMin = 0;      ///< lower clamp of h (length units), > 0
  double hMax = 0;      ///< upper clamp of h (length units), >= hMin; also h where H = 0
  double grading = 1;   ///< alpha of the envelope, >= 0
};

/// @brief The `hessian` node. At each inner point of the lattice u, H is the Hessian by central
/// differences (step: the lattice spacing; exact for polynomials of degree <= 3), |lambda|max its
/// eigenvalue of largest magnitude, h = clamp(c / sqrt|lambda|max, hMin, hMax). The envelope
/// h^_i = min_j (h_j + grading ||x_i - x_j||) over the inner points is computed exactly (a
/// branch-and-bound search per point) and interpolated multilinearly; outside the inner points'
/// box the node reads the value at the nearest point of the box.
/// Lipschitz: h^ is grading-Lipschitz on the lattice points, but its multilinear interpolant
/// can be steeper, up to sqrt(D) grading (e.g. at the apex of a sampled cone: the D edges leaving
/// the apex all rise by grading * spacing). So lipschitz(box) is not the grading but the largest
/// gradient norm of the interpolant over the cells the box meets, computed exactly per cell (at
/// the cell's corners, from the differences along its edges): sound, at most sqrt(D) grading, and
/// about grading where h^ is smooth.
/// @param u the samples of u; every axis needs at least 4 points
/// @param spacing c, clamps and grading
/// @param source how u was given, for describe() (e.g. "u \"x^2 + y^2\"")
/// @throw std::invalid_argument for bad parameters or a lattice too small
template <int D>
FieldPtr<D> makeHessianField(const ScalarLattice<D>& u, const HessianSpacing& spacing, const std::string& source);

/// Spacing values at scattered points (D coordinates each).
template <int D>
struct SpacingSamples {
  std::vector<Vec<D>> points;    ///< length units
  std::vector<double> spacing;   ///< > 0, length units
};

/// @brief The `samples` node: h^(x) = min_i (h_i + grading ||x - p_i||), evaluated exactly
/// (branch and bound over a kd-tree of the samples): exactly grading-Lipschitz, h^(p_i) <= h_i,
/// and the largest such function.
/// @param samples at least one sample
/// @param grading alpha >= 0
/// @param source how the samples were given, for describe() (e.g. "file \"errors.csv\"")
/// @throw std::invalid_argument for no sample, non-finite points, spacing <= 0 or grading < 0
template <int D>
FieldPtr<D> makeSamplesField(SpacingSamples<D> samples, double grading, const std::string& source);

}  // namespace wellspaced
