// The bundled example scenes through the public API, with the paper's guarantees checked on the
// result by methods that share nothing with the generator: an x-sweep for spacing (every pair
// closer than g(p) is examined), brute-force nearest seeds for coverage.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "checks.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

/// min ||p - q|| / min(g(p), g(q)) over all pairs closer than max(g(p), g(q)), by an x-sweep:
/// from each point, both ways along x, every point nearer in x than its own g.
double sweepSpacingRatio(const std::vector<std::array<double, 3>>& pts, const std::vector<double>& g) {
  std::vector<std::size_t> order(pts.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return pts[a][0] < pts[b][0]; });
  double worst = std::numeric_limits<double>::infinity();
  auto pair = [&](std::size_t i, std::size_t j) {
    const double dx = pts[i][0] - pts[j][0], dy = pts[i][1] - pts[j][1], dz = pts[i][2] - pts[j][2];
    worst = std::min(worst, std::sqrt(dx * dx + dy * dy + dz * dz) / std::min(g[i], g[j]));
  };
  for (std::size_t a = 0; a < order.size(); ++a) {
    const std::size_t i = order[a];
    for (std::size_t b = a + 1; b < order.size() && pts[order[b]][0] - pts[i][0] < g[i]; ++b) pair(i, order[b]);
    for (std::size_t b = a; b-- > 0 && pts[i][0] - pts[order[b]][0] < g[i];) pair(i, order[b]);
  }
  return worst;
}

struct Figures {
  std::size_t points = 0;
  double spacingRatio = 0, coverageRatio = 0, delta = 0;
  int probes = 0;
};

Figures checkExample(const std::string& name) {
  Scene scene = loadScene(std::string(WELLSPACED_SOURCE_DIR) + "/examples/" + name);
  const SeedSet seeds = generate(scene, {});
  const auto& domain = *scene.geometry3.domain;
  const auto& field = *scene.geometry3.spacing;
  const double scale = seeds.report.scale;
  Figures f;
  f.points = seeds.points.size();
  f.delta = seeds.report.delta;
  std::vector<Vec<3>> pts(seeds.points.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = Vec<3>{seeds.points[i]};
    EXPECT_TRUE(domain.contains(pts[i])) << "seed " << i << " outside";
    EXPECT_DOUBLE_EQ(seeds.spacing[i], scale * field.value(pts[i]));
  }
  f.spacingRatio = sweepSpacingRatio(seeds.points, seeds.spacing);
  std::mt19937_64 rng(5);
  for (int k = 0; k < 200000 && f.probes < 400; ++k) {
    const Vec<3> x = test::uniformIn(domain.bounds(), rng);
    const double gx = scale * field.value(x);
    if (domain.signedBound(x) > -gx) continue;  // interior: the cell around x lies in the domain
    ++f.probes;
    f.coverageRatio = std::max(f.coverageRatio, test::nearestDistance(pts, x) / gx);
  }
  std::printf("%s: %zu points, spacing ratio %.4f (>= 1), coverage ratio %.4f over %d interior probes (<= %.4f)\n",
              name.c_str(), f.points, f.spacingRatio, f.coverageRatio, f.probes, f.delta);
  return f;
}

TEST(Examples, GradedBracketIsAWellSpacedSample) {
  const Figures f = checkExample("graded-bracket.json");
  EXPECT_GT(f.points, 10000u);
  EXPECT_GE(f.spacingRatio, 1.0);
  EXPECT_GT(f.probes, 100);
  EXPECT_LE(f.coverageRatio, f.delta);
}

TEST(Examples, BlockWithHoleIsAWellSpacedSample) {
  const Figures f = checkExample("block-with-hole.json");
  EXPECT_GT(f.points, 10000u);
  EXPECT_GE(f.spacingRatio, 1.0);
  EXPECT_GT(f.probes, 100);
  EXPECT_LE(f.coverageRatio, f.delta);
}

}  // namespace
}  // namespace wellspaced

namespace wellspaced {
namespace {

// The band is derived from the formula: wherever the boundary term is the smallest term, the
// grid's distance is the true one (within the grid's accuracy), so the formula is exact there.
TEST(BoundaryBand, ReachesAsFarAsTheBoundaryTermMatters) {
  Scene scene = parseScene(R"({"domain": {"box": {"min": [0, 0, 0], "max": [1, 0.6, 0.5]}},
                               "spacing": {"min": [{"constant": 0.05},
                                                   {"boundary": {"size": 0.01, "grading": 0.5}}]},
                               "grid": {"voxel_size": 0.01}})",
                           "band.json");
  const Report r = prepareSpacing(scene, {});
  // The boundary term is below the cap 0.05 up to distance 0.05 / 0.5 = 0.1.
  EXPECT_GE(r.bandWidth, 0.1);
  EXPECT_NEAR(r.voxelSize, 0.01, 1e-8);  // OpenVDB keeps it in single precision
  std::mt19937_64 rng(3);
  const AABB<3> box{Vec<3>{{0, 0, 0}}, Vec<3>{{1, 0.6, 0.5}}};
  int near = 0;
  for (int k = 0; k < 3000; ++k) {
    const Vec<3> x = test::uniformIn(box, rng);
    double d = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) d = std::min({d, x[i] - box.lo[i], box.hi[i] - x[i]});
    const double expected = std::min(0.05, std::max(0.01, 0.5 * d));
    const double got = scene.geometry3.spacing->value(x);
    if (0.5 * d < 0.05) ++near;
    ASSERT_NEAR(got, expected, 0.5 * 0.01) << "at distance " << d << " from the boundary";
  }
  EXPECT_GT(near, 1000);
}

TEST(BoundaryBand, NoGridWithoutABoundaryTerm) {
  Scene scene = parseScene(R"({"domain": {"box": {"min": [0, 0, 0], "max": [1, 1, 1]}},
                               "spacing": {"min": [{"constant": 0.05}, {"point": {"at": [0, 0, 0], "size": 0.01}}]}})",
                           "nogrid.json");
  const Report r = prepareSpacing(scene, {});
  EXPECT_EQ(r.voxelSize, 0.0);
  EXPECT_EQ(r.gridVoxels, 0u);
  EXPECT_DOUBLE_EQ(r.lipschitz, 1.0);
  EXPECT_DOUBLE_EQ(r.scale, 0.4);
}

}  // namespace
}  // namespace wellspaced
