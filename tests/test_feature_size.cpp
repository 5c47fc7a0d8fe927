// The feature_size term through the public API: a thin slab gets seeds across its thickness,
// which a formula without the term does not give it. Checked on the seeds alone: for every
// vertical segment through the slab on a lattice of columns, the seeds within one spacing of it
// must form three layers across the thickness (see layeredColumns).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <cstdio>
#include <string>
#include <vector>

#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

constexpr double kThickness = 0.05;  // examples/thin-slab.json: [0, 1]^2 x [0, 0.05] minus a ball
constexpr double kHoleRadius = 0.2;  // ... of radius 0.2 centred at (0.5, 0.5, 0.025)

struct Columns {
  int checked = 0;  ///< columns through the slab (away from the hole)
  int layered = 0;  ///< of them, with three layers of seeds
  double spacing = 0;  ///< largest g at the columns' midpoints
};

/// For columns on a 20 x 20 lattice (none within the thickness of the hole), the seeds whose
/// horizontal distance to the column is below g at its midpoint (the spacing there). A column is
/// layered when three of them are at least g/2 apart in height (counted greedily from the lowest
/// up), the lowest in the bottom third of the thickness and the highest in the top third.
Columns layeredColumns(const Scene& scene, const SeedSet& seeds) {
  Columns c;
  const int n = 20;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = (i + 0.5) / n, y = (j + 0.5) / n;
      const double g = seeds.report.scale * scene.geometry3.spacing->value(Vec<3>{{x, y, kThickness / 2}});
      if (std::hypot(x - 0.5, y - 0.5) < kHoleRadius + kThickness) continue;  // nor the hole's wall
      ++c.checked;
      c.spacing = std::max(c.spacing, g);
      std::vector<double> z;
      for (const auto& p : seeds.points)
        if (std::hypot(p[0] - x, p[1] - y) < g) z.push_back(p[2]);
      std::sort(z.begin(), z.end());
      int layers = 0;
      double last = -std::numeric_limits<double>::infinity();
      for (const double h : z)
        if (h >= last + g / 2) {
          ++layers;
          last = h;
        }
      if (layers >= 3 && z.front() < kThickness / 3 && z.back() > 2 * kThickness / 3) ++c.layered;
    }
  return c;
}

std::string slabScene(const std::string& spacing) {
  return R"({"domain": {"difference": [{"box": {"min": [0, 0, 0], "max": [1, 1, 0.05]}},
                                       {"sphere": {"center": [0.5, 0.5, 0.025], "radius": 0.2}}]},
             "spacing": )" + spacing + R"(, "generator": {"seed": 3}})";
}

TEST(FeatureSize, ThinSlabGetsThreeLayersOfSeedsAcrossItsThickness) {
  Scene scene = loadScene(std::string(WELLSPACED_SOURCE_DIR) + "/examples/thin-slab.json");
  const SeedSet seeds = generate(scene, {});
  const Columns c = layeredColumns(scene, seeds);
  std::printf("thin slab: %zu seeds, voxel %g, alpha %.4f, %d of %d columns with three layers (g <= %.4f)\n",
              seeds.points.size(), seeds.report.voxelSize, seeds.report.lipschitz, c.layered, c.checked, c.spacing);
  EXPECT_TRUE(scene.geometry3.spacing->usesFeatureSize());
  EXPECT_GT(c.checked, 250);
  EXPECT_EQ(c.layered, c.checked);
  EXPECT_LT(seeds.report.lipschitz, scene.generator.beta);  // sqrt(3) * grading 0.2: not scaled
  EXPECT_EQ(seeds.report.scale, 1);
  // The spacing across the slab is a quarter of its thickness, to the estimate's accuracy.
  EXPECT_NEAR(c.spacing, kThickness / 4, seeds.report.voxelSize);
}

TEST(FeatureSize, WithoutTheTermTheSlabHasNoLayers) {
  // The same criterion on the seeds of the constant alone fails: it tells the difference.
  Scene scene = parseScene(slabScene(R"({"constant": 0.5})"), "constant.json");
  const SeedSet seeds = generate(scene, {});
  const Columns c = layeredColumns(scene, seeds);
  std::printf("constant only: %zu seeds, %d of %d columns with three layers\n", seeds.points.size(), c.layered,
              c.checked);
  EXPECT_GT(c.checked, 250);
  EXPECT_LT(c.layered, c.checked / 10);
}

}  // namespace
}  // namespace wellspaced
