/// @file sample_surfaces.h
/// @brief The 2D step of the boundary pass (the paper's Section 4.4): a g-spaced set on the parts
///        of the primitives' surfaces that bound the domain, filtered against the corner and
///        crease seeds placed before it, ready to be passed to the interior generator as FixedSeeds.
///
/// Every primitive surface is a union of patches with an exact parameterization of [0, 1]^2: a
/// box face (affine), or one of the six faces of the cube [-1, 1]^3 radially projected onto a
/// sphere. Each patch is refined by bisection in parameter space: a cell is dropped when the
/// domain's conservative classification proves that its image holds no boundary point, and split
/// while a sound bound of its image's diameter exceeds a sound lower bound of g around it. One
/// uniform candidate per leaf cell, kept if it is on the domain's boundary, gives a 1-sample of the
/// boundary surface away from where it meets other primitives (see sampleSurfaces); a greedy
/// maximal independent set of the conflict graph ||p - q|| < min(g(p), g(q)), with the
/// lower-dimensional seeds placed first, is then the surface part of a g-spaced boundary sample.
/// Both steps run in parallel and give the same result for any thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/csg/sharp_features.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/generate_points.h"

namespace wellspaced {

struct SurfaceSamplingOptions {
  std::uint64_t seed = 1;           ///< randomness: the same seed gives the same seeds
  double relativeTolerance = 1e-9;  ///< times the domain's largest extent: the offset of the two-sided
                                    ///< boundary test and the margin of the cells' boxes (length ratio)
  double creaseRefinement = 4;      ///< cells over which another primitive's membership may change
                                    ///< (near creases: a cell can be partly hidden) are refined to
                                    ///< diameter g / this (>= 1)
  int maxDepth = 96;                ///< bisections of a patch's parameter square (about half per axis)
                                    ///< after which a cell still too large counts as unresolved
  std::uint64_t maxCells = 100'000'000;  ///< refuse (LimitError) work needing more leaf cells
  int threads = 0;                  ///< worker threads; 0: all cores (the result never depends on it)
  bool keepCandidates = false;      ///< fill SurfaceSeeds::candidatePoints (to check maximality)
};

struct SurfaceSeeds {
  FixedSeeds<3> seeds;                 ///< surface seeds only (not the lower-dimensional ones passed in)
  std::vector<SurfaceId> surface;      ///< the primitive surface of each seed (box face 0..5, spheres -1)
  std::uint64_t patches = 0;           ///< patches refined (box faces of positive area, 6 per sphere)
  std::uint64_t cells = 0;             ///< leaf cells, one candidate drawn in each
  std::uint64_t candidates = 0;        ///< of which on the domain's boundary (the filter's input)
  std::uint64_t unresolvedCells = 0;   ///< leaves at maxDepth still larger than the split rule allows
                                       ///< (0: the 1-sample property holds)
  double estimatedCells = 0;           ///< the estimate checked against maxCells before the work
  double secondsRefine = 0;            ///< refinement and candidate drawing
  double secondsFilter = 0;            ///< sorting and the greedy filter
  std::vector<Vec<3>> candidatePoints; ///< with options.keepCandidates: every boundary candidate
};

/// @brief Seeds on the domain's boundary surfaces for g = scale * field.
/// Every boundary point x lies in a leaf cell of image diameter <= g(x). Where no other primitive's
/// membership changes over the cell, the cell is wholly on the boundary or not at all, so its
/// candidate is within g(x) of x (a 1-sample) and the filter makes the seeds with `lower` a
/// (2 + alpha_g)-sample there (Lemma 5). Where another surface crosses (a crease), a cell can be
/// partly hidden and its candidate rejected; those cells are refined to g / creaseRefinement, so
/// such an x is within g(x) / creaseRefinement of a crease, which the crease seeds in `lower`
/// cover: within (2 + alpha_g) g + 2 g / creaseRefinement (for alpha_g <= sqrt(2) - 1).
/// The filter is the greedy independent set for the order (colour, tile, priority) of tiles no
/// smaller than the largest g, as in generateWellSpacedPoints.
/// @param domain a 3D CSG of boxes and spheres
/// @param field the spacing formula (bound to its distance grid if it has boundary terms)
/// @param scale the factor of Lemma 6 (> 0)
/// @param lower the corner and crease seeds already placed, with their g (length units); surface
///        candidates conflict with them
/// @param options seed, tolerances and limits
/// @throw LimitError if the estimated or the actual number of leaf cells exceeds options.maxCells
/// @throw std::invalid_argument if scale, relativeTolerance or creaseRefinement is out of range,
///        or lower.points and lower.spacing differ in size
SurfaceSeeds sampleSurfaces(const CsgDomain<3>& domain, const SpacingField<3>& field, double scale,
                            const FixedSeeds<3>& lower, const SurfaceSamplingOptions& options);

}  // namespace wellspaced
