/// @file boundary_pass.h
/// @brief The paper's Section 4.4 for CSG domains: seeds on the boundary first, by dimension —
///        every corner, a g_b-spaced set along each crease, then on the surfaces — so that the
///        interior filter's candidates are repelled from the boundary by the same conflict rule.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "wellspaced/csg/boundary_distance.h"
#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/generate_points.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

/// The seeds of the boundary pass, corners first, then crease, then surface seeds.
struct BoundarySeeds {
  FixedSeeds<3> seeds;                       ///< positions and g_b at each
  std::vector<std::uint8_t> dimension;       ///< 0, 1 or 2 per seed
  std::vector<std::array<int, 3>> surfaces;  ///< surface indices (surfaceTable), -1 filled
};

/// @brief The surfaces of the domain's primitives with the indices seeds carry.
std::vector<SurfaceEntry> surfaceTable(const CsgDomain<3>& domain);

/// @brief The distance to the boundary at its own points: 0. There every `boundary` term
/// max(size, grading * dist(x, boundary)) is its size, which the grid's trilinear values (a small
/// fraction of a voxel there) give only up to their error; bound to the formula for the boundary
/// pass, it needs no grid, so the pass can run while the grid is made. Sound only at points of the
/// boundary (its bounds over a box are those of the box's boundary points), the only points at
/// which the pass evaluates or bounds the formula.
std::shared_ptr<const BoundaryDistance<3>> distanceOnTheBoundary();

/// @brief Place the boundary seeds: exact corners and creases from the CSG (findSharpFeatures),
/// then the surfaces (sampleSurfaces), each conflicting with all seeds placed before it by
/// ||p - q|| < min(g_b(p), g_b(q)), g_b = boundaryScale * field.
/// @param field the formula, its `boundary` terms bound to distanceOnTheBoundary()
/// @param boundaryScale the factor of Lemma 6 divided by the boundary ratio c
/// @param seed randomness; the same seed gives the same seeds
/// @param threads worker threads (0: all cores); the seeds never depend on it
/// @param[out] report counts per dimension, candidates and seconds are filled in
BoundarySeeds placeBoundarySeeds(const CsgDomain<3>& domain, const SpacingField<3>& field, double boundaryScale,
                                 std::uint64_t seed, int threads, BoundaryReport& report);

}  // namespace wellspaced
