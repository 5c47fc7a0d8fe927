// The Plummer model: the sampler against the enclosed mass M(r) (Kolmogorov-Smirnov) and the
// distribution function's kinetic energy, and the slope analysis (the paper's Lemmas 8 and 9,
// corrected) against its asymptotic forms and against Monte Carlo counts. Fixed seeds throughout.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "wellspaced/fields/plummer.h"
#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::vector<double> radii(const PlummerStars& s, const Vec<3>& center) {
  std::vector<double> r;
  for (const auto& p : s.positions) r.push_back(distance(p, center));
  return r;
}

/// sup |F_n - F| of the sample against the CDF.
template <class Cdf>
double kolmogorovSmirnov(std::vector<double> sample, Cdf&& cdf) {
  std::sort(sample.begin(), sample.end());
  const double n = double(sample.size());
  double d = 0;
  for (std::size_t i = 0; i < sample.size(); ++i) {
    const double f = cdf(sample[i]);
    d = std::max({d, (i + 1) / n - f, f - i / n});
  }
  return d;
}

TEST(PlummerSampling, RadiiFollowTheEnclosedMassKolmogorovSmirnov) {
  // Critical value of the one-sample KS statistic at level 0.001: 1.95 / sqrt(n).
  const std::uint64_t n = 20000;
  for (double cutoff : {1.0, kPlummerDefaultMassCutoff}) {
    PlummerSampling model;
    model.stars = n;
    model.scale = 0.7;
    model.center = Vec<3>{{1, -2, 0.5}};
    model.massCutoff = cutoff;
    std::mt19937_64 rng(2024);
    const PlummerStars stars = samplePlummer(model, rng);
    const std::vector<double> r = radii(stars, model.center);
    const double ks = kolmogorovSmirnov(r, [&](double x) { return plummerEnclosedMass(x / model.scale) / cutoff; });
    std::printf("mass cut-off %g: KS statistic %.5f over %llu stars (critical %.5f at level 0.001)\n", cutoff, ks,
                static_cast<unsigned long long>(n), 1.95 / std::sqrt(double(n)));
    EXPECT_LT(ks, 1.95 / std::sqrt(double(n)));
    EXPECT_LE(*std::max_element(r.begin(), r.end()), stars.cutoffRadius * (1 + 1e-12));
    // Isotropy: the mean direction is ~0, the mean squared z-component of the direction ~1/3.
    double mz = 0, mz2 = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const double z = (stars.positions[i][2] - model.center[2]) / r[i];
      mz += z / n;
      mz2 += z * z / n;
    }
    EXPECT_NEAR(mz, 0, 4 / std::sqrt(3.0 * n));
    EXPECT_NEAR(mz2, 1.0 / 3, 4 * std::sqrt(4.0 / 45 / n));
  }
  // The cut-off radius a (m^(-2/3) - 1)^(-1/2).
  PlummerSampling m;
  m.stars = 1;
  std::mt19937_64 rng(1);
  EXPECT_NEAR(samplePlummer(m, rng).cutoffRadius, 38.7137, 1e-4);
}

TEST(PlummerSampling, SameSeedSameStarsAndVelocitiesLeavePositionsAlone) {
  PlummerSampling model;
  model.stars = 500;
  std::mt19937_64 a(9), b(9), c(10);
  const PlummerStars s1 = samplePlummer(model, a);
  const PlummerStars s2 = samplePlummer(model, b);
  const PlummerStars s3 = samplePlummer(model, c);
  EXPECT_EQ(s1.positions, s2.positions);
  EXPECT_NE(s1.positions, s3.positions);
  EXPECT_TRUE(s1.velocities.empty());
  model.velocities = true;
  std::mt19937_64 d(9);
  const PlummerStars s4 = samplePlummer(model, d);
  EXPECT_EQ(s1.positions, s4.positions);
  EXPECT_EQ(s4.velocities.size(), 500u);
}

TEST(PlummerSampling, VelocitiesBoundAndWithTheModelsKineticEnergy) {
  // Plummer units: the kinetic energy is T = 3 pi / 64 (G = M = a = 1), so <v^2> = 2T = 3 pi / 32;
  // in virial units (a = 3 pi / 16) <v^2> = 1/2 (T = 1/4, E = -1/4).
  for (double scale : {1.0, kPlummerVirialScale}) {
    PlummerSampling model;
    model.stars = 40000;
    model.scale = scale;
    model.massCutoff = 1;
    model.velocities = true;
    std::mt19937_64 rng(77);
    const PlummerStars s = samplePlummer(model, rng);
    double mean = 0, meanSquare = 0;
    int escaping = 0;
    for (std::size_t i = 0; i < s.positions.size(); ++i) {
      const double v2 = squaredNorm(s.velocities[i]);
      mean += v2 / model.stars;
      meanSquare += v2 * v2 / model.stars;
      const double r = norm(s.positions[i]) / scale;
      const double escape2 = 2 / scale / std::sqrt(1 + r * r);  // v_esc^2 = 2 (1 + r^2)^(-1/2) / a
      if (v2 >= escape2) ++escaping;
    }
    const double expected = scale == 1 ? 3 * kPi / 32 : 0.5;
    const double error = std::sqrt((meanSquare - mean * mean) / model.stars);
    std::printf("a = %.4f: <v^2> = %.5f, model %.5f (standard error %.5f)\n", scale, mean, expected, error);
    EXPECT_NEAR(mean, expected, 4 * error);
    EXPECT_EQ(escaping, 0);
  }
}

TEST(PlummerSampling, RejectsBadModels) {
  std::mt19937_64 rng(1);
  PlummerSampling m;
  m.stars = 0;
  EXPECT_THROW(samplePlummer(m, rng), std::invalid_argument);
  m.stars = 10;
  m.scale = 0;
  EXPECT_THROW(samplePlummer(m, rng), std::invalid_argument);
  m.scale = 1;
  m.massCutoff = 1.5;
  EXPECT_THROW(samplePlummer(m, rng), std::invalid_argument);
  m.massCutoff = 0;
  EXPECT_THROW(samplePlummer(m, rng), std::invalid_argument);
}

TEST(PlummerAnalysis, RadiusOfSlopeIsTheRootAndApproachesTheAsymptoticForm) {
  const double k = plummerSlopeConstant();
  EXPECT_NEAR(k, 2.6866533, 1e-7);
  for (double n : {1e3, 1e6, 1e9, 1e12}) {
    for (double s : {1.0, 0.4}) {
      for (double a : {0.3, 1.0}) {
        const double r = plummerRadiusOfSlope(s, n, a);
        EXPECT_NEAR(plummerSpacingDerivative(r, n, a), s, 1e-12 * s) << n << " " << s;
        // r^2 = a^2 (c^3 + 1/2) + O(c^-3), c^3 = s^3 N / K^3.
        const double c3 = s * s * s * n / (k * k * k);
        EXPECT_NEAR(r * r / (a * a), c3 + 0.5, 2 / c3 + 1e-12 * c3) << n << " " << s;
        EXPECT_NEAR(plummerRadiusOfSlopeAsymptotic(s, n, a), a * std::sqrt(c3), 1e-9 * a * std::sqrt(c3));
      }
    }
  }
  // The paper's K1 ~ 1/K^(2/3) would put r_1 at 0.517 sqrt(N); the root is at K^(-3/2) sqrt(N) = 0.227 sqrt(N).
  EXPECT_NEAR(plummerRadiusOfSlope(1, 1e12, 1) / 1e6, std::pow(k, -1.5), 1e-6);
}

TEST(PlummerAnalysis, ExpectedStarsBeyondTheLipschitzRadiusTendToAConstant) {
  const double k = plummerSlopeConstant();
  const double limit = 1.5 * k * k * k;  // (3/2) K^3
  EXPECT_NEAR(limit, 29.0888, 1e-4);
  for (double n : {1e3, 1e4, 1e6, 1e9}) {
    const PlummerSlopeAnalysis one = analyzePlummerSlope(1, n, 2.0);
    EXPECT_NEAR(one.expectedBeyondAsymptotic, limit, 1e-12);
    // E = (3/2) K^3 - (21/8) K^6 / N + O(N^-2): a constant, not Theta(1/sqrt(N)).
    EXPECT_NEAR(one.expectedBeyond, limit - 21.0 / 8 * std::pow(k, 6) / n, 1e5 / (n * n) + 1e-11) << n;
    EXPECT_GT(one.expectedBeyond, 28);
    // P(none beyond) = (1 - E/N)^N, between exp(-E - E^2/N) and exp(-E): ~2e-13, not 1 - Theta(1/sqrt(N)).
    EXPECT_LE(one.probabilityNoneBeyond, std::exp(-one.expectedBeyond) * (1 + 1e-12));
    EXPECT_GE(one.probabilityNoneBeyond, std::exp(-one.expectedBeyond - one.expectedBeyond * one.expectedBeyond / n));
    const PlummerSlopeAnalysis beta = analyzePlummerSlope(0.4, n, 2.0);
    EXPECT_NEAR(beta.expectedBeyondAsymptotic, limit / (0.4 * 0.4 * 0.4), 1e-9);
  }
}

TEST(PlummerAnalysis, MonteCarloCountsMatchTheFormula) {
  // Untruncated clusters of N stars: the mean number beyond r_s over many clusters, against
  // N (1 - M(r_s / a)); and the fraction of clusters with no star beyond r_1, against M^N.
  const std::uint64_t n = 1000;
  const int clusters = 400;
  PlummerSampling model;
  model.stars = n;
  model.scale = 0.5;
  model.massCutoff = 1;
  std::mt19937_64 rng(31337);
  for (double s : {1.0, 0.4}) {
    const PlummerSlopeAnalysis a = analyzePlummerSlope(s, double(n), model.scale);
    double total = 0;
    for (int c = 0; c < clusters; ++c) {
      const PlummerStars stars = samplePlummer(model, rng);
      for (const auto& p : stars.positions) total += norm(p) > a.radius;
    }
    const double mean = total / clusters;
    const double error = std::sqrt(a.expectedBeyond / clusters);  // Poisson-like counts
    std::printf("slope %.2g: r = %.5g, stars beyond: Monte Carlo %.4f (%d clusters of %llu), formula %.4f, N -> inf %.4f\n",
                s, a.radius, mean, clusters, static_cast<unsigned long long>(n), a.expectedBeyond,
                a.expectedBeyondAsymptotic);
    EXPECT_NEAR(mean, a.expectedBeyond, 4 * error);
  }
}

}  // namespace
}  // namespace wellspaced
