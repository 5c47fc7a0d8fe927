/// @file poisson.cpp
/// @brief Uniform Poisson points in a scene's domain (rejection from the domain's box).
#include "wellspaced/poisson.h"

#include <tbb/parallel_for.h>

#include "sampling.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/random.h"

namespace wellspaced {

namespace {

/// Candidates per point before the domain counts as too thin a part of its box.
constexpr std::uint64_t kCandidatesPerPoint = 10000;

template <int D>
std::vector<Point3> poissonIn(const Scene& scene, const CsgDomain<D>& domain, std::uint64_t count, std::uint64_t seed) {
  const AABB<D> box = domain.bounds();
  if (box.empty()) throw InputError(scene.file + ": /domain: the domain is empty, no points can lie in it");
  const std::uint64_t stream = mix64(seed ^ 0x706f6973736f6eULL);  // "poisson"
  auto candidate = [&](std::uint64_t i) {
    Point3 p{0, 0, 0};
    for (int k = 0; k < D; ++k) p[k] = box.lo[k] + unitInterval(mix64(stream + D * i + k)) * (box.hi[k] - box.lo[k]);
    return p;
  };
  auto inside = [&](const Point3& p) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) x[k] = p[k];
    return domain.contains(x);
  };
  std::vector<Point3> points = firstAccepted(count, count * kCandidatesPerPoint + 1000000, candidate, inside);
  if (points.size() < count)
    throw InputError(scene.file +
                     ": /domain: the domain fills less than 1e-4 of its bounding box; uniform "
                     "points cannot be drawn from the box");
  return points;
}

}  // namespace

SeedSet poissonSample(const Scene& scene, const Report& prepared, std::uint64_t count, std::uint64_t seed) {
  SeedSet out;
  out.dimension = scene.dimension;
  out.points = scene.dimension == 3 ? poissonIn(scene, *scene.geometry3.domain, count, seed)
                                    : poissonIn(scene, *scene.geometry2.domain, count, seed);
  out.spacing.resize(out.points.size());
  tbb::parallel_for(std::size_t{0}, out.points.size(),
                    [&](std::size_t i) { out.spacing[i] = spacingAt(scene, prepared, out.points[i]); });
  out.report = prepared;
  out.report.points = out.points.size();
  out.report.seed = seed;
  return out;
}

}  // namespace wellspaced
