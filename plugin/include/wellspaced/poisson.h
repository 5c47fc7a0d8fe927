/// @file poisson.h
/// @brief The baseline the paper argues against: points of the uniform Poisson process.
#pragma once

#include <cstdint>

#include "wellspaced/wellspaced.h"

namespace wellspaced {

/// @brief `count` points of the uniform Poisson process in the scene's domain, conditioned on their
/// number: independent and uniform over the domain (uniform in its box, kept when inside by the
/// exact membership test). Each candidate is a hash of (seed, its index), so the points never
/// depend on the thread count.
/// @param scene a 2D scene gives z = 0
/// @param prepared prepareSpacing's report for the scene: each point's spacing is g there
/// @param count the number of points
/// @param seed the random seed
/// @throw InputError if the domain is empty or fills less than 1e-4 of its box (names the scene)
SeedSet poissonSample(const Scene& scene, const Report& prepared, std::uint64_t count, std::uint64_t seed);

}  // namespace wellspaced
