#include "boundary_pass.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "wellspaced/csg/sharp_features.h"
#include "wellspaced/generator/sample_sharp_features.h"
#include "wellspaced/generator/sample_surfaces.h"

namespace wellspaced {

namespace {

constexpr const char* kFaceNames[6] = {"-x", "+x", "-y", "+y", "-z", "+z"};

/// First surface index of each primitive (boxes take six).
std::vector<int> firstSurfaceIndex(const CsgDomain<3>& domain) {
  std::vector<int> first;
  int next = 0;
  for (const CsgNode<3>* p : domain.primitives()) {
    first.push_back(next);
    next += p->op == CsgOp::Box ? 6 : 1;
  }
  return first;
}

/// Whether x lies on the surface s of its primitive, within tol.
bool onSurface(const CsgNode<3>& p, int face, const Vec<3>& x, double tol) {
  if (p.op == CsgOp::Sphere) return std::abs(distance(x, p.center) - p.radius) <= tol;
  const int axis = face / 2;
  const double plane = face % 2 ? p.box.hi[axis] : p.box.lo[axis];
  if (std::abs(x[axis] - plane) > tol) return false;
  for (int i = 0; i < 3; ++i)
    if (i != axis && (x[i] < p.box.lo[i] - tol || x[i] > p.box.hi[i] + tol)) return false;
  return true;
}

/// A point on the boundary up to rounding (a projection onto a sphere can land 1e-17 outside
/// it) moved into the closed domain by the smallest of a fixed sequence of steps along the axes
/// and diagonals, so every seed passes the exact membership test; at most 1e-10 of the domain's
/// size, far below the 1e-9 to which boundary seeds lie on their surfaces.
Vec<3> intoDomain(const CsgDomain<3>& domain, Vec<3> x) {
  if (domain.contains(x)) return x;
  const double size = domain.bounds().maxExtent();
  for (double step = 1e-15 * size; step <= 1e-10 * size; step *= 2)
    for (int d = 1; d < 27; ++d) {
      Vec<3> y = x;
      for (int i = 0, rest = d; i < 3; ++i, rest /= 3) y[i] += step * ((rest % 3 + 1) % 3 - 1);
      if (domain.contains(y)) return y;
    }
  return x;
}

class DistanceOnTheBoundary final : public BoundaryDistance<3> {
 public:
  double distance(const Vec<3>&) const override { return 0; }
  double reach() const override { return std::numeric_limits<double>::infinity(); }
  void bounds(const AABB<3>&, double& lo, double& hi) const override { lo = hi = 0; }
};

}  // namespace

std::shared_ptr<const BoundaryDistance<3>> distanceOnTheBoundary() {
  return std::make_shared<const DistanceOnTheBoundary>();
}

std::vector<SurfaceEntry> surfaceTable(const CsgDomain<3>& domain) {
  std::vector<SurfaceEntry> table;
  for (const CsgNode<3>* p : domain.primitives()) {
    if (p->op == CsgOp::Sphere) {
      table.push_back({int(table.size()), p->primitiveId, -1, p->path});
      continue;
    }
    for (int face = 0; face < 6; ++face)
      table.push_back({int(table.size()), p->primitiveId, face, p->path + " face " + kFaceNames[face]});
  }
  return table;
}

BoundarySeeds placeBoundarySeeds(const CsgDomain<3>& domain, const SpacingField<3>& field, double boundaryScale,
                                 std::uint64_t seed, int threads, BoundaryReport& report) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<int> first = firstSurfaceIndex(domain);
  auto indexOf = [&](const SurfaceId& s) { return first[s.primitive] + std::max(s.face, 0); };

  const SharpFeatures features = findSharpFeatures(domain);
  report.creaseCurves = features.creases.size();
  FeatureSeeds lower = sampleSharpFeatures(features, field, boundaryScale, seed);
  report.creaseCandidates = lower.candidates;

  SurfaceSamplingOptions surfaceOptions;
  surfaceOptions.seed = seed;
  surfaceOptions.threads = threads;
  const SurfaceSeeds onSurfaces = sampleSurfaces(domain, field, boundaryScale, lower.seeds, surfaceOptions);
  report.surfaceCandidates = onSurfaces.candidates;
  report.surfaceCellsUnresolved = onSurfaces.unresolvedCells;

  BoundarySeeds out;
  out.seeds = std::move(lower.seeds);
  out.seeds.points.insert(out.seeds.points.end(), onSurfaces.seeds.points.begin(), onSurfaces.seeds.points.end());
  out.seeds.spacing.insert(out.seeds.spacing.end(), onSurfaces.seeds.spacing.begin(), onSurfaces.seeds.spacing.end());
  for (std::size_t i = 0; i < out.seeds.points.size(); ++i) {
    const Vec<3> x = intoDomain(domain, out.seeds.points[i]);
    if (x == out.seeds.points[i]) continue;
    out.seeds.points[i] = x;
    out.seeds.spacing[i] = boundaryScale * field.value(x);
  }
  // Corners carry the surfaces through them (found again here: a corner is where at least three
  // surfaces, or a crease and a surface, meet, so the first three in index order identify it).
  const double tol = 1e-9 * std::max(domain.bounds().maxExtent(), 1e-300);
  for (std::size_t i = 0; i < lower.dimension.size(); ++i) {
    std::array<int, 3> ids{-1, -1, -1};
    if (lower.dimension[i] == 0) {
      int n = 0;
      for (const CsgNode<3>* p : domain.primitives())
        for (int face = 0; face < (p->op == CsgOp::Box ? 6 : 1) && n < 3; ++face)
          if (onSurface(*p, p->op == CsgOp::Box ? face : -1, out.seeds.points[i], tol))
            ids[n++] = indexOf({p->primitiveId, p->op == CsgOp::Box ? face : -1});
    } else {
      ids[0] = indexOf(lower.surfaces[i][0]);
      ids[1] = indexOf(lower.surfaces[i][1]);
      if (ids[1] < ids[0]) std::swap(ids[0], ids[1]);
    }
    out.dimension.push_back(std::uint8_t(lower.dimension[i]));
    out.surfaces.push_back(ids);
    ++report.pointsByDimension[lower.dimension[i]];
  }
  for (const SurfaceId& s : onSurfaces.surface) {
    out.dimension.push_back(2);
    out.surfaces.push_back({indexOf(s), -1, -1});
    ++report.pointsByDimension[2];
  }
  report.surfaces = surfaceTable(domain);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace wellspaced
