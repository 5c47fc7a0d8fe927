#include "wellspaced/generator/sample_sharp_features.h"

#include <algorithm>

#include "seed_index.h"
#include "wellspaced/generator/random.h"

namespace wellspaced {

namespace {

struct CreaseCandidate {
  std::uint64_t priority;
  std::size_t crease;
  Vec<3> x;
  double g;
};

/// Split [s0, s1] (arc length along the crease) until each cell is shorter than the lower bound
/// of g over a box holding its part of the curve, then draw one candidate in each cell.
void oversample(const CreaseCurve& c, std::size_t creaseIndex, double s0, double s1, const SpacingField<3>& field,
                double scale, std::uint64_t hash, int depth, std::vector<CreaseCandidate>& out) {
  const double length = s1 - s0;
  // The sub-curve lies within length / 2 of its middle point (arc length >= chord).
  const Vec<3> middle = c.pointAtLength(0.5 * (s0 + s1));
  const AABB<3> box = AABB<3>{middle, middle}.expanded(0.5 * length);
  if (length > scale * field.bounds(box).lo && depth < 60) {
    oversample(c, creaseIndex, s0, 0.5 * (s0 + s1), field, scale, mix64(hash ^ 1), depth + 1, out);
    oversample(c, creaseIndex, 0.5 * (s0 + s1), s1, field, scale, mix64(hash ^ 2), depth + 1, out);
    return;
  }
  const Vec<3> x = c.pointAtLength(s0 + unitInterval(mix64(hash)) * length);
  out.push_back({mix64(hash ^ 0x9e37), creaseIndex, x, scale * field.value(x)});
}

}  // namespace

FeatureSeeds sampleSharpFeatures(const SharpFeatures& features, const SpacingField<3>& field, double scale,
                                 std::uint64_t seed) {
  FeatureSeeds out;
  AABB<3> bounds;
  for (const auto& x : features.corners) bounds.extend(x);
  // The seed index must hold every crease point: an arc lies within its circle's bounding cube.
  for (const auto& c : features.creases) {
    if (c.kind == CreaseCurve::Kind::Arc) {
      bounds.extend(AABB<3>{c.center, c.center}.expanded(c.radius));
    } else {
      bounds.extend(c.from);
      bounds.extend(c.to);
    }
  }
  if (bounds.empty()) return out;
  LocalSeedIndex<3> index(bounds.lo, std::max(bounds.maxExtent(), 1e-300));
  for (const Vec<3>& x : features.corners) {
    const double g = scale * field.value(x);
    index.insert(x, g);
    out.seeds.points.push_back(x);
    out.seeds.spacing.push_back(g);
    out.dimension.push_back(0);
    out.surfaces.push_back({});
  }
  std::vector<CreaseCandidate> candidates;
  const std::uint64_t seedHash = mix64(seed ^ 0xc0ffee);
  for (std::size_t k = 0; k < features.creases.size(); ++k)
    oversample(features.creases[k], k, 0, features.creases[k].length(), field, scale, mix64(seedHash + k), 0,
               candidates);
  out.candidates = candidates.size();
  std::sort(candidates.begin(), candidates.end(), [](const CreaseCandidate& a, const CreaseCandidate& b) {
    return a.priority != b.priority ? a.priority < b.priority : a.crease < b.crease;
  });
  for (const CreaseCandidate& c : candidates) {
    if (index.conflicts(c.x, c.g)) continue;
    index.insert(c.x, c.g);
    out.seeds.points.push_back(c.x);
    out.seeds.spacing.push_back(c.g);
    out.dimension.push_back(1);
    out.surfaces.push_back(features.creases[c.crease].surfaces);
  }
  return out;
}

}  // namespace wellspaced
