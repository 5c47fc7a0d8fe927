/// @file point_limit.h
/// @brief The point limit, checked before any work: a cheap lower bound of the size of any
///        maximal g-spaced set of a domain, and the refusal when it exceeds the limit.
#pragma once

#include <cstdint>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {

/// @brief A lower bound of the size of any maximal g-spaced set, g = scale * field (a
/// (2 + alpha)-sample with alpha <= sqrt(2) - 1): every ball of radius (2 + sqrt(2) - 1) g holds a
/// point, so a box of volume V inside the domain, with g <= h on it, holds at least about
/// V / ball(2.5 h) points. Summed over the boxes of a coarse, fixed subdivision.
/// @param threads at most this many threads (0: all cores); the same bound for any count
template <int D>
double estimatePointsLowerBound(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                                int threads = 0);

/// @brief Refuse work that needs more than maxPoints points, before doing any.
/// @param threads as estimatePointsLowerBound's
/// @throw LimitError "the spacing needs at least about N points, more than the limit M; ..."
template <int D>
void refuseAbovePointLimit(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                           std::uint64_t maxPoints, int threads = 0);

}  // namespace wellspaced
