// The boundary pass (the paper's Section 4.4) through the public API, on known and random CSG
// scenes: corners present, crease and surface seeds exactly on their surfaces, spacing across
// all dimensions, coverage up to the boundary, the Delaunay balls near the boundary, and the
// seed files carrying dimensions and surfaces. Every check is independent of the generator.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>

#include "checks.h"
#include "csg_builders.h"
#include "wellspaced/certificate.h"
#include "wellspaced/csg/sharp_features.h"
#include "wellspaced/mesh.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

Vec<3> vec(const std::array<double, 3>& p) { return Vec<3>{p}; }

/// Distance from x to the surface of a primitive's face (box: the face rectangle's plane, with x
/// required inside the rectangle up to tol; sphere: the sphere).
double offsetFromSurface(const CsgNode<3>& p, int face, const Vec<3>& x, double tol) {
  if (p.op == CsgOp::Sphere) return std::abs(distance(x, p.center) - p.radius);
  const int axis = face / 2;
  for (int i = 0; i < 3; ++i)
    if (i != axis && (x[i] < p.box.lo[i] - tol || x[i] > p.box.hi[i] + tol)) return 1e300;
  return std::abs(x[axis] - (face % 2 ? p.box.hi[axis] : p.box.lo[axis]));
}

std::string boxJson(const Vec<3>& lo, const Vec<3>& hi) {
  char s[200];
  std::snprintf(s, sizeof s, R"({"box": {"min": [%.17g, %.17g, %.17g], "max": [%.17g, %.17g, %.17g]}})", lo[0], lo[1],
                lo[2], hi[0], hi[1], hi[2]);
  return s;
}

std::string sphereJson(const Vec<3>& c, double r) {
  char s[200];
  std::snprintf(s, sizeof s, R"({"sphere": {"center": [%.17g, %.17g, %.17g], "radius": %.17g}})", c[0], c[1], c[2], r);
  return s;
}

std::string sceneJson(const std::string& domain, const std::string& spacing, const std::string& generator = "{}") {
  return R"({"format": "wellspaced-scene/1", "dimension": 3, "domain": )" + domain + R"(, "spacing": )" + spacing +
         R"(, "generator": )" + generator + "}";
}

/// Random scenes like the sharp-feature tests': an operator over a box, a ball and a second box,
/// with a constant or a graded spacing.
std::string randomScene(int k, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const Vec<3> lo{{0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)}};
  const Vec<3> hi{{0.7 + 0.3 * u(rng), 0.7 + 0.3 * u(rng), 0.7 + 0.3 * u(rng)}};
  const Vec<3> c{{0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng), 0.2 + 0.6 * u(rng)}};
  const double r = 0.2 + 0.3 * u(rng);
  const Vec<3> blo = c + Vec<3>{{-0.1, -0.1, -0.1}}, bhi = c + Vec<3>{{0.2 + 0.2 * u(rng), 0.3, 0.25}};
  const char* op = k % 3 == 0 ? "union" : k % 3 == 1 ? "difference" : "intersection";
  const std::string domain = std::string(R"({")") + op + R"(": [)" + boxJson(lo, hi) + ", " + sphereJson(c, r) +
                             (k % 3 == 2 ? "" : ", " + boxJson(blo, bhi)) + "]}";
  char spacing[300];
  if (k % 2 == 0)
    std::snprintf(spacing, sizeof spacing, R"({"constant": %.6g})", 0.09 + 0.05 * u(rng));
  else
    std::snprintf(spacing, sizeof spacing,
                  R"({"min": [{"constant": 0.16}, {"point": {"at": [%.6g, %.6g, %.6g], "size": 0.05, "grading": %.3g}}]})",
                  c[0], c[1], c[2], k % 4 == 1 ? 0.3 : 1.0);
  return sceneJson(domain, spacing);
}

/// g at each seed as the scene defines it: boundary seeds at g / c.
std::vector<double> expectedSpacing(const Scene& scene, const SeedSet& seeds) {
  std::vector<double> g(seeds.points.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    g[i] = spacingAt(scene, seeds.report, seeds.points[i]);
    if (seeds.featureDimension[i] < 3) g[i] /= scene.generator.boundaryRatio;
  }
  return g;
}

/// Probes in the domain: uniform ones, and as many within g of the boundary, drawn on the
/// primitives' surfaces (kept where the independent membership oracle says the surface bounds
/// the domain) and pushed inward by up to one spacing.
std::vector<Vec<3>> coverageProbes(const Scene& scene, const Report& report, std::mt19937_64& rng, int count) {
  const CsgDomain<3>& d = *scene.geometry3.domain;
  std::vector<Vec<3>> probes;
  std::uniform_real_distribution<double> u(0, 1);
  for (int tries = 0; int(probes.size()) < count && tries < 100 * count; ++tries) {
    const Vec<3> x = test::uniformIn(d.bounds(), rng);
    if (test::member(d.root(), x, true)) probes.push_back(x);
  }
  const double eps = 1e-7;
  for (int tries = 0; int(probes.size()) < 2 * count && tries < 200 * count; ++tries) {
    const CsgNode<3>& p = *d.primitives()[rng() % d.primitives().size()];
    Vec<3> x, n;
    if (p.op == CsgOp::Sphere) {
      std::normal_distribution<double> z(0, 1);
      n = Vec<3>{{z(rng), z(rng), z(rng)}};
      n = (1 / norm(n)) * n;
      x = p.center + p.radius * n;
    } else {
      const int face = int(rng() % 6), axis = face / 2;
      x = test::uniformIn(p.box, rng);
      x[axis] = face % 2 ? p.box.hi[axis] : p.box.lo[axis];
      n[axis] = face % 2 ? 1 : -1;
    }
    const bool in = test::member(d.root(), x - eps * n, true), out = test::member(d.root(), x + eps * n, true);
    if (in == out) continue;
    const Vec<3> inward = in ? -1.0 * n : n;
    const double gx = spacingAt(scene, report, x.c);
    const Vec<3> probe = x + u(rng) * gx * inward;
    if (test::member(d.root(), probe, true)) probes.push_back(probe);
  }
  return probes;
}

/// Everything the issue asks of one scene; returns the worst coverage ratio over delta.
double checkBoundaryConformity(const std::string& json, const std::string& name, std::mt19937_64& rng) {
  SCOPED_TRACE(name + ": " + json);
  Scene scene = parseScene(json, name);
  const SeedSet seeds = generate(scene, {});
  const CsgDomain<3>& d = *scene.geometry3.domain;
  const double size = d.bounds().maxExtent();
  const BoundaryReport& b = seeds.report.boundary;
  EXPECT_TRUE(b.conform);
  EXPECT_EQ(b.pointsByDimension[0] + b.pointsByDimension[1] + b.pointsByDimension[2] + b.pointsByDimension[3],
            seeds.points.size());
  EXPECT_GT(b.pointsByDimension[2], 0u);
  EXPECT_GT(b.pointsByDimension[3], 0u);

  // Every corner of the CSG is a seed of dimension 0 (moved into the closed domain by rounding
  // at most).
  const SharpFeatures features = findSharpFeatures(d);
  for (const Vec<3>& corner : features.corners) {
    bool found = false;
    for (std::size_t i = 0; i < seeds.points.size() && !found; ++i)
      found = seeds.featureDimension[i] == 0 && distance(vec(seeds.points[i]), corner) <= 1e-9 * size;
    EXPECT_TRUE(found) << "corner (" << corner[0] << ", " << corner[1] << ", " << corner[2] << ") missing";
  }
  // Crease seeds on both of their surfaces (so on the curve where they meet) within 1e-9, surface
  // seeds on theirs within 1e-6, all on the boundary; interior seeds inside.
  for (std::size_t i = 0; i < seeds.points.size(); ++i) {
    const Vec<3> x = vec(seeds.points[i]);
    const int dim = seeds.featureDimension[i];
    if (dim == 3) {
      EXPECT_TRUE(test::member(d.root(), x, true));
      continue;
    }
    const double tol = (dim == 2 ? 1e-6 : 1e-9) * size;
    EXPECT_LE(std::abs(d.signedBound(x)), tol) << "seed " << i << " of dimension " << dim << " off the boundary";
    const int surfaces = dim == 2 ? 1 : dim == 1 ? 2 : 0;
    for (int k = 0; k < surfaces; ++k) {
      const SurfaceEntry& s = b.surfaces.at(seeds.surfaces[i][k]);
      EXPECT_LE(offsetFromSurface(*d.primitives()[s.primitive], s.face, x, tol), tol)
          << "seed " << i << " of dimension " << dim << " off " << s.path;
    }
  }
  // Spacing across all dimensions, brute force. Two corners may be closer than g: both are
  // features of the domain and both are kept (where that happens the domain's feature size is
  // below the formula's spacing, which the feature_size term is for).
  const std::vector<double> g = expectedSpacing(scene, seeds);
  std::vector<Vec<3>> pts;
  for (const auto& p : seeds.points) pts.push_back(vec(p));
  double worstRatio = 1e300;
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j)
      if (seeds.featureDimension[i] != 0 || seeds.featureDimension[j] != 0)
        worstRatio = std::min(worstRatio, distance(pts[i], pts[j]) / std::min(g[i], g[j]));
  EXPECT_GE(worstRatio, 1 - 1e-12);
  // Coverage up to the boundary. The control: without the seeds within 2.5 g of the boundary,
  // the same probes must find the hole (so they do reach the boundary).
  const double delta = seeds.report.delta;
  std::vector<Vec<3>> deep;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (-d.signedBound(pts[i]) >= 2.5 * g[i]) deep.push_back(pts[i]);
  double worst = 0, worstWithoutBoundaryLayer = 0;
  for (const Vec<3>& x : coverageProbes(scene, seeds.report, rng, 1500)) {
    const double gx = spacingAt(scene, seeds.report, x.c);
    const double ratio = test::nearestDistance(pts, x) / gx;
    worst = std::max(worst, ratio);
    worstWithoutBoundaryLayer = std::max(worstWithoutBoundaryLayer, test::nearestDistance(deep, x) / gx);
    EXPECT_LE(ratio, delta) << "probe (" << x[0] << ", " << x[1] << ", " << x[2] << ")";
  }
  EXPECT_GT(worstWithoutBoundaryLayer, delta);
  return worst / delta;
}

TEST(Boundary, KnownScenesConformToTheirBoundary) {
  std::mt19937_64 rng(3);
  const std::string box = boxJson(Vec<3>{{0, 0, 0}}, Vec<3>{{1, 0.8, 0.6}});
  const std::string ball = sphereJson(Vec<3>{{0.5, 0.4, 0.6}}, 0.3);
  const std::string domains[] = {
      box,
      sphereJson(Vec<3>{{0, 0, 0}}, 0.5),
      R"({"union": [)" + box + ", " + boxJson(Vec<3>{{1, 0, 0}}, Vec<3>{{1.5, 0.8, 0.6}}) + "]}",
      R"({"intersection": [)" + box + ", " + sphereJson(Vec<3>{{0.5, 0.4, 0.3}}, 0.55) + "]}",
      R"({"difference": [)" + box + ", " + ball + "]}",
      R"({"difference": [)" + sphereJson(Vec<3>{{0, 0, 0}}, 0.5) + ", " + boxJson(Vec<3>{{0, 0, 0}}, Vec<3>{{1, 1, 1}}) + "]}",
      R"({"union": [)" + sphereJson(Vec<3>{{0, 0, 0}}, 0.4) + ", " + sphereJson(Vec<3>{{0.5, 0, 0}}, 0.35) + "]}"};
  int k = 0;
  for (const std::string& domain : domains)
    checkBoundaryConformity(sceneJson(domain, R"({"constant": 0.1})"), "known" + std::to_string(k++), rng);
}

TEST(Boundary, RandomScenesConformToTheirBoundary) {
  std::mt19937_64 rng(41);
  double worst = 0;
  for (int k = 0; k < 16; ++k)
    worst = std::max(worst, checkBoundaryConformity(randomScene(k, rng), "random" + std::to_string(k), rng));
  std::printf("worst coverage over 16 random scenes: %.3f of delta\n", worst);
}

TEST(Boundary, DelaunayBallsStayNearTheDomainAndTetsUnderTheReportedBound) {
  // A block with a hole, and the graded bracket's domain (whose balls' circle touches the plate:
  // a tangency, where a corner found twice a hair apart once made a flat tet), with and without
  // the boundary pass.
  const std::string domains[] = {
      R"({"difference": [)" + boxJson(Vec<3>{{0, 0, 0}}, Vec<3>{{1, 0.7, 0.4}}) + ", " +
          sphereJson(Vec<3>{{0.5, 0.35, 0.4}}, 0.22) + "]}",
      R"({"union": [)" + boxJson(Vec<3>{{0, 0, 0}}, Vec<3>{{1, 1, 0.2}}) + ", " +
          sphereJson(Vec<3>{{0.3, 0.5, 0.35}}, 0.25) + ", " + sphereJson(Vec<3>{{0.7, 0.5, 0.35}}, 0.25) + "]}"};
  for (const std::string& domain : domains) {
  double share[2];
  for (int conform = 0; conform < 2; ++conform) {
    Scene scene = parseScene(sceneJson(domain, R"({"constant": 0.06})",
                                       conform ? R"({"conform": true})" : R"({"conform": false})"),
                             "block.json");
    const SeedSet seeds = generate(scene, {});
    const DelaunayQuality q =
        delaunayQuality(delaunayTetrahedralize(seeds.points, 0), *scene.geometry3.domain, 5);
    share[conform] = double(q.outsideCenterTets) / double(q.domainTets);
    std::printf("conform %s: %zu points, %.2f%% of %llu domain tets with circumcenter outside, deepest %.3f R; "
                "circumcenter-inside tets radius-edge p99 %.3f max %.3f (report bound %.3f)\n",
                conform ? "on " : "off", seeds.points.size(), 100 * share[conform],
                (unsigned long long)q.domainTets, q.maxOutsideDepth, q.centerInsideRadiusEdgeP99,
                q.centerInsideRadiusEdgeMax, seeds.report.radiusEdgeBound);
    // A Delaunay ball's center is never farther outside than its radius: its vertices are seeds
    // in the domain. Checked, not assumed.
    EXPECT_LE(q.maxOutsideDepth, 1 + 1e-9);
    if (conform) {
      EXPECT_LE(q.centerInsideRadiusEdgeMax, seeds.report.radiusEdgeBound);
    }
    EXPECT_TRUE(std::isfinite(seeds.report.radiusEdgeBound));
  }
  EXPECT_LT(share[1], 0.5 * share[0]);
  }
}

TEST(Boundary, SameSeedsForAnyThreadCountAndThroughAPlyFile) {
  std::mt19937_64 rng(5);
  Scene scene = parseScene(randomScene(1, rng), "random.json");
  GenerateOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const SeedSet a = generate(scene, one), b = generate(scene, two);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.featureDimension, b.featureDimension);
  EXPECT_EQ(a.surfaces, b.surfaces);
  const std::string path = ::testing::TempDir() + "boundary_seeds.ply";
  writeSeeds(a, path);
  const SeedSet back = readSeeds(path);
  EXPECT_EQ(back.points, a.points);
  EXPECT_EQ(back.spacing, a.spacing);
  EXPECT_EQ(back.featureDimension, a.featureDimension);
  EXPECT_EQ(back.surfaces, a.surfaces);
  std::remove(path.c_str());
}

TEST(Boundary, BoundarySeedsReadEachBoundaryTermAtItsSize) {
  // On the boundary dist(x, boundary) = 0, so a `boundary` term is its size there: the pass reads
  // the formula so, without the grid, while the grid is made. With scale 1 (alpha < beta), and
  // with scale beta / alpha (grading 0.6 >= beta 0.4: the pass runs again once alpha is known).
  // Checked against the formula written out, and against the grid's value, the same at the
  // default voxel size (the grid's error on the boundary times the grading is below the size).
  const Vec<3> at{{0.3, 0.3, 0.3}};
  for (const double grading : {0.3, 0.6}) {
    SCOPED_TRACE(grading);
    char spacing[300];
    std::snprintf(spacing, sizeof spacing,
                  R"({"min": [{"constant": 0.12}, {"boundary": {"size": 0.04, "grading": %g}},
                              {"point": {"at": [0.3, 0.3, 0.3], "size": 0.02, "grading": 0.3}}]})",
                  grading);
    Scene scene = parseScene(sceneJson(R"({"difference": [)" + boxJson(Vec<3>{{0, 0, 0}}, Vec<3>{{1, 1, 0.8}}) +
                                           ", " + sphereJson(Vec<3>{{0.5, 0.5, 0.8}}, 0.3) + "]}",
                                       spacing, R"({"lipschitz": "scale", "boundary_ratio": 1.25})"),
                             "graded.json");
    const SeedSet seeds = generate(scene, {});
    const Report& r = seeds.report;
    EXPECT_EQ(r.scale < 1, grading > 0.4);
    EXPECT_EQ(r.boundary.alongsideGrid, r.scale == 1);
    const double boundaryScale = r.scale / 1.25;
    std::size_t onBoundary = 0;
    for (std::size_t i = 0; i < seeds.points.size(); ++i) {
      if (seeds.featureDimension[i] == 3) continue;
      ++onBoundary;
      const Vec<3> x = vec(seeds.points[i]);
      const double formula = std::min({0.12, 0.04, std::max(0.02, 0.3 * distance(x, at))});
      EXPECT_NEAR(seeds.spacing[i], boundaryScale * formula, 1e-12 * formula) << "seed " << i;
      EXPECT_NEAR(seeds.spacing[i], spacingAt(scene, r, seeds.points[i]) / 1.25, 1e-12 * formula) << "seed " << i;
    }
    EXPECT_EQ(onBoundary, r.boundary.pointsByDimension[0] + r.boundary.pointsByDimension[1] +
                              r.boundary.pointsByDimension[2]);
    EXPECT_GT(onBoundary, 500u);
  }
}

TEST(Boundary, ConformOffPlacesInteriorSeedsOnlyAndSaysSo) {
  Scene scene = parseScene(sceneJson(boxJson(Vec<3>{{0, 0, 0}}, Vec<3>{{1, 1, 1}}), R"({"constant": 0.15})",
                                     R"({"conform": false})"),
                           "box.json");
  const SeedSet seeds = generate(scene, {});
  EXPECT_FALSE(seeds.report.boundary.conform);
  EXPECT_EQ(seeds.report.boundary.skipped, "generator.conform is false");
  EXPECT_EQ(seeds.report.boundary.pointsByDimension[3], seeds.points.size());
  for (auto dim : seeds.featureDimension) EXPECT_EQ(dim, 3);
}

}  // namespace
}  // namespace wellspaced
