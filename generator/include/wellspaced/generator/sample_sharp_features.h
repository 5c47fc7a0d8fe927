/// @file sample_sharp_features.h
/// @brief The first, lower-dimensional steps of the boundary pass (the paper's Section 4.4):
///        every corner of the domain becomes a seed, then each crease curve gets a g-spaced set
///        along it by the same oversample-and-filter scheme in one dimension.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "wellspaced/csg/sharp_features.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/generate_points.h"

namespace wellspaced {

struct FeatureSeeds {
  FixedSeeds<3> seeds;                              ///< corners first, then crease seeds
  std::vector<int> dimension;                       ///< 0 corner, 1 crease
  std::vector<std::array<SurfaceId, 2>> surfaces;   ///< crease seeds: the two surfaces; corners: none
  std::uint64_t candidates = 0;                     ///< crease candidates generated
};

/// @brief Seeds on the sharp features: all corners, and along every crease piece a 1-sample of
/// g = scale * field (every point x of the curve has a candidate within g(x) along it; cells are
/// split until their arc length is below a sound lower bound of g around them) filtered greedily
/// in a seed-fixed priority order against the corners and the crease seeds already accepted.
/// @param features from findSharpFeatures
/// @param field the spacing formula; @param scale the factor of Lemma 6
/// @param seed randomness (the same seed gives the same seeds)
FeatureSeeds sampleSharpFeatures(const SharpFeatures& features, const SpacingField<3>& field, double scale,
                                 std::uint64_t seed);

}  // namespace wellspaced
