// The paper's observation made checkable (Section 5): stars drawn from the Plummer model are not
// well-spaced for their own spacing function, while the generator's points for the same spacing
// are; and what the report says about plummer terms that reach beyond the radius where ls' = beta.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "checks.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

std::string example(const char* name) { return std::string(WELLSPACED_SOURCE_DIR) + "/examples/" + name; }

/// The stars of the scene's plummer terms, drawn with the model's own parameters.
std::vector<Vec<3>> starsOf(const Scene& scene, std::uint64_t seed) {
  std::vector<Vec<3>> all;
  std::mt19937_64 rng(seed);
  for (const PlummerTerm& t : scene.plummerTerms) {
    PlummerSampling model;
    model.stars = std::uint64_t(t.stars);
    model.scale = t.scale;
    model.center = Vec<3>{t.center};
    const PlummerStars s = samplePlummer(model, rng);
    all.insert(all.end(), s.positions.begin(), s.positions.end());
  }
  return all;
}

TEST(TwoGalaxies, RawStarsAreNotWellSpacedForTheirOwnSpacing) {
  const Scene scene = loadScene(example("two-galaxies.json"));
  ASSERT_EQ(scene.plummerTerms.size(), 2u);
  // One galaxy against its own ls: clustering makes the closest pairs far closer than ls.
  const PlummerTerm& big = scene.plummerTerms[0];
  PlummerSampling model;
  model.stars = std::uint64_t(big.stars);
  model.scale = big.scale;
  model.center = Vec<3>{big.center};
  std::mt19937_64 rng(11);
  const std::vector<Vec<3>> stars = samplePlummer(model, rng).positions;
  std::vector<double> ls;
  for (const auto& p : stars) ls.push_back(plummerSpacing(distance(p, model.center), big.stars, big.scale));
  const double own = test::bruteForceSpacingRatio(stars, ls);
  // Both galaxies against the scene's formula (the min with the cap), inside the domain.
  std::vector<Vec<3>> inside;
  std::vector<double> g;
  for (const auto& p : starsOf(scene, 12))
    if (scene.geometry3.domain->contains(p)) {
      inside.push_back(p);
      g.push_back(scene.geometry3.spacing->value(p));
    }
  const double formula = test::gridSpacingRatio(inside, g, 0.15);
  std::printf("raw stars: spacing ratio %.4f for %zu stars against their own ls, %.4f for %zu stars of both "
              "galaxies against the scene's formula\n",
              own, stars.size(), formula, inside.size());
  EXPECT_LT(own, 0.1);
  EXPECT_LT(formula, 0.1);
}

TEST(TwoGalaxies, GeneratedPointsAreWellSpacedAndTheCapIsReported) {
  Scene scene = loadScene(example("two-galaxies.json"));
  const SeedSet seeds = generate(scene, {});
  std::vector<Vec<3>> pts;
  for (const auto& p : seeds.points) pts.push_back(Vec<3>{p});
  const double ratio = test::gridSpacingRatio(pts, seeds.spacing, *std::max_element(seeds.spacing.begin(), seeds.spacing.end()));
  std::printf("two galaxies: %zu points, spacing ratio %.4f, alpha %.4f, scale %g\n", pts.size(), ratio,
              seeds.report.lipschitz, seeds.report.scale);
  EXPECT_GT(pts.size(), 20000u);
  EXPECT_GE(ratio, 1.0);
  // Both clusters reach beyond r_beta inside the box; the cap keeps alpha below beta.
  ASSERT_EQ(seeds.report.plummer.size(), 2u);
  for (const PlummerTermReport& p : seeds.report.plummer) {
    EXPECT_EQ(p.action, "capped") << p.summary;
    EXPECT_GT(p.reach, p.radiusBeta);
    EXPECT_GT(p.slopeAtReach, seeds.report.beta);
  }
  EXPECT_LT(seeds.report.lipschitz, seeds.report.beta);
  EXPECT_EQ(seeds.report.scale, 1);
  const std::string json = reportToJson(seeds.report);
  EXPECT_NE(json.find("\"action\": \"capped\""), std::string::npos);
}

TEST(TwoGalaxies, WithoutTheCapGIsScaledAndNearTheCenterNothingIsNeeded) {
  const std::string galaxy = R"("plummer": {"center": [0, 0, 0], "stars": 1000, "scale": 0.5})";
  Scene far = parseScene(R"({"domain": {"box": {"min": [-6, -6, -6], "max": [6, 6, 6]}}, "spacing": {)" + galaxy + "}}",
                         "far.json");
  const Report scaled = prepareSpacing(far, {});
  ASSERT_EQ(scaled.plummer.size(), 1u);
  EXPECT_EQ(scaled.plummer[0].action, "scaled") << scaled.plummer[0].summary;
  EXPECT_NEAR(scaled.plummer[0].reach, 6 * std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(scaled.lipschitz, scaled.plummer[0].slopeAtReach, 1e-9 * scaled.lipschitz);
  EXPECT_NEAR(scaled.scale, scaled.beta / scaled.lipschitz, 1e-15);
  EXPECT_NE(scaled.plummer[0].summary.find("so g was scaled by beta/alpha"), std::string::npos);

  Scene near = parseScene(R"({"domain": {"box": {"min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5]}}, "spacing": {)" +
                              galaxy + "}}",
                          "near.json");
  const Report within = prepareSpacing(near, {});
  EXPECT_EQ(within.plummer[0].action, "within") << within.plummer[0].summary;
  EXPECT_LT(within.plummer[0].reach, within.plummer[0].radiusBeta);
  EXPECT_EQ(within.scale, 1);
}

}  // namespace
}  // namespace wellspaced
