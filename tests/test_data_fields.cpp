// Spacing from data: the `samples` node against the brute-force envelope min_i (h_i + a|x - p_i|),
// the `hessian` node against closed forms (a constant Hessian, a Gaussian bump), the envelope's
// Lipschitz property and that it never exceeds the raw spacing, sound bounds, the .vdb reader,
// and the error messages. Random inputs come from std::mt19937_64 with explicit seeds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "checks.h"
#include "wellspaced/errors.h"
#include "wellspaced/fields/data_fields.h"

namespace wellspaced {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <int D>
AABB<D> cube(double lo, double hi) {
  return AABB<D>{Vec<D>::filled(lo), Vec<D>::filled(hi)};
}

/// A random box inside the region, from tiny to half its size.
template <int D>
AABB<D> randomBox(const AABB<D>& region, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double size = region.maxExtent() * std::pow(10.0, -3 + 2.7 * u(rng));
  AABB<D> b;
  for (int i = 0; i < D; ++i) {
    b.lo[i] = region.lo[i] + u(rng) * (region.hi[i] - region.lo[i]);
    b.hi[i] = b.lo[i] + size * (0.2 + 0.8 * u(rng));
  }
  return b;
}

/// Every value at the corners and random points of random boxes lies within bounds(box), and
/// every slope between two of its points is at most lipschitz(box).
template <int D>
void expectSoundBoxes(const SpacingField<D>& f, const AABB<D>& region, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int outside = 0, steeper = 0;
  for (int k = 0; k < 300; ++k) {
    const AABB<D> box = randomBox(region, rng);
    const Interval iv = f.bounds(box);
    const double lip = f.lipschitz(box);
    std::vector<Vec<D>> xs;
    for (int m = 0; m < (1 << D); ++m) {
      Vec<D> c;
      for (int i = 0; i < D; ++i) c[i] = (m >> i) & 1 ? box.hi[i] : box.lo[i];
      xs.push_back(c);
    }
    for (int i = 0; i < 30; ++i) xs.push_back(test::uniformIn(box, rng));
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double v = f.value(xs[i]);
      if (!(iv.lo <= v && v <= iv.hi)) ++outside;
      if (i > 0 && std::abs(v - f.value(xs[i - 1])) > lip * distance(xs[i], xs[i - 1]) + 1e-13) ++steeper;
    }
  }
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(steeper, 0);
}

template <int D>
SpacingSamples<D> randomSamples(std::size_t n, std::mt19937_64& rng) {
  SpacingSamples<D> s;
  std::uniform_real_distribution<double> h(0.01, 0.2);
  for (std::size_t i = 0; i < n; ++i) {
    s.points.push_back(test::uniformIn(cube<D>(0, 1), rng));
    s.spacing.push_back(h(rng));
  }
  return s;
}

template <int D>
double bruteEnvelope(const SpacingSamples<D>& s, double alpha, const Vec<D>& x) {
  double best = kInf;
  for (std::size_t i = 0; i < s.points.size(); ++i) best = std::min(best, s.spacing[i] + alpha * distance(x, s.points[i]));
  return best;
}

template <int D>
void checkSamplesExact(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (double alpha : {0.3, 0.0, 2.0}) {
    for (std::size_t n : {std::size_t(1), std::size_t(3000)}) {
      const SpacingSamples<D> s = randomSamples<D>(n, rng);
      const FieldPtr<D> f = makeSamplesField<D>(s, alpha, "test");
      int wrong = 0;
      for (int k = 0; k < 400; ++k) {
        const Vec<D> x = test::uniformIn(cube<D>(-0.5, 1.5), rng);
        if (f->value(x) != bruteEnvelope(s, alpha, x)) ++wrong;
      }
      EXPECT_EQ(wrong, 0) << "alpha " << alpha << " n " << n;
    }
  }
}

TEST(SamplesField, EqualsTheBruteForceEnvelope3D) { checkSamplesExact<3>(1); }
TEST(SamplesField, EqualsTheBruteForceEnvelope2D) { checkSamplesExact<2>(2); }

TEST(SamplesField, IsGradingLipschitzNeverAboveTheSamplesWithSoundBounds) {
  std::mt19937_64 rng(3);
  const double alpha = 0.25;
  const SpacingSamples<3> s = randomSamples<3>(2000, rng);
  const FieldPtr<3> f = makeSamplesField<3>(s, alpha, "file \"x.csv\"");
  int above = 0, steeper = 0;
  double steepest = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) above += f->value(s.points[i]) > s.spacing[i];
  for (int k = 0; k < 20000; ++k) {
    const Vec<3> x = test::uniformIn(cube<3>(-0.2, 1.2), rng);
    const Vec<3> y = k % 2 ? test::uniformIn(cube<3>(-0.2, 1.2), rng) : x + Vec<3>{{1e-3, -2e-3, 5e-4}};
    const double slope = std::abs(f->value(x) - f->value(y)) / distance(x, y);
    steepest = std::max(steepest, slope);
    steeper += slope > alpha * (1 + 1e-12);
  }
  EXPECT_EQ(above, 0);
  EXPECT_EQ(steeper, 0);
  EXPECT_GT(steepest, 0.9 * alpha);  // the constant is tight
  EXPECT_EQ(f->lipschitz(cube<3>(0, 1)), alpha);
  expectSoundBoxes<3>(*f, cube<3>(-0.2, 1.2), 4);
  // The lower bound is the exact minimum over the box, up to the rounding slack.
  for (int k = 0; k < 50; ++k) {
    const AABB<3> box = randomBox(cube<3>(0, 1), rng);
    double exact = kInf;
    for (std::size_t i = 0; i < s.points.size(); ++i)
      exact = std::min(exact, s.spacing[i] + alpha * box.distanceTo(s.points[i]));
    EXPECT_NEAR(f->bounds(box).lo, exact, 1e-11);
  }
  EXPECT_EQ(f->describe(), "samples(file \"x.csv\", 2000 samples, grading 0.25)");
  EXPECT_EQ(f->boundaryReach(cube<3>(0, 1), kInf), 0);
}

TEST(SamplesField, RejectsBadSamples) {
  SpacingSamples<2> s;
  EXPECT_THROW(makeSamplesField<2>(s, 0.3, ""), std::invalid_argument);
  s.points.push_back(Vec<2>{{0, 0}});
  s.spacing.push_back(0);
  EXPECT_THROW(makeSamplesField<2>(s, 0.3, ""), std::invalid_argument);
  s.spacing[0] = 1;
  EXPECT_THROW(makeSamplesField<2>(s, -1, ""), std::invalid_argument);
  EXPECT_NO_THROW(makeSamplesField<2>(s, 0, ""));
}

// ---------------------------------------------------------------------------------------------
// hessian

HessianSpacing spacing(double c, double hMin, double hMax, double grading) {
  HessianSpacing p;
  p.c = c;
  p.hMin = hMin;
  p.hMax = hMax;
  p.grading = grading;
  return p;
}

TEST(HessianField, ConstantHessianGivesConstantSpacing) {
  // u = x^2 + 100 y^2: H = diag(2, 200, 0), |lambda|max = 200, h = c / sqrt(200).
  const AABB<3> region{Vec<3>{{0, 0, 0}}, Vec<3>{{1, 0.5, 0.25}}};
  const ScalarLattice<3> u = sampleExpression<3>("x^2 + 100*y^2", region, 32);
  EXPECT_EQ(u.dims, (std::array<int, 3>{35, 19, 11}));  // inner 33 x 17 x 9 plus one on each side
  std::mt19937_64 rng(5);
  for (double c : {1.0, 0.1, 100.0}) {
    const FieldPtr<3> f = makeHessianField<3>(u, spacing(c, 0.01, 1, 0.3), "u");
    const double expected = std::min(std::max(c / std::sqrt(200.0), 0.01), 1.0);
    double worst = 0;
    for (int k = 0; k < 500; ++k) worst = std::max(worst, std::abs(f->value(test::uniformIn(region.expanded(0.3), rng)) - expected));
    EXPECT_LT(worst, 1e-9 * expected) << "c " << c;
    EXPECT_LT(f->lipschitz(region), 1e-6);
  }
  const AABB<2> square{Vec<2>{{-1, -1}}, Vec<2>{{1, 1}}};
  const FieldPtr<2> g = makeHessianField<2>(sampleExpression<2>("x^2 + 100*y^2", square, 20), spacing(1, 0.01, 1, 0.3), "u");
  EXPECT_NEAR(g->value(Vec<2>{{0.3, -0.7}}), 1 / std::sqrt(200.0), 1e-9);
}

/// u = exp(-rho^2 / 2), rho = |x - 0.5| / sigma: H = (u / sigma^2) (x x^T / sigma^2 - I) has the
/// eigenvalues (u / sigma^2)(rho^2 - 1) (radial) and -u / sigma^2 (twice), so
/// h = c sigma exp(rho^2 / 4) / sqrt(max(|rho^2 - 1|, 1)), clamped.
struct GaussianBump {
  double sigma = 0.2, c = 0.05, hMin = 1e-3, hMax = 0.2;
  std::string expression() const {
    const double s2 = 2 * sigma * sigma;
    return "exp(-((x-0.5)^2 + (y-0.5)^2 + (z-0.5)^2) / " + std::to_string(s2) + ")";
  }
  double h(const Vec<3>& x) const {
    const double rho2 = squaredNorm(x - Vec<3>::filled(0.5)) / (sigma * sigma);
    const double v = c * sigma * std::exp(rho2 / 4) / std::sqrt(std::max(std::abs(rho2 - 1), 1.0));
    return std::min(std::max(v, hMin), hMax);
  }
};

TEST(HessianField, GaussianBumpMatchesTheClosedForm) {
  const GaussianBump bump;
  const AABB<3> region = cube<3>(0, 1);
  const int resolution = 48;
  const ScalarLattice<3> u = sampleExpression<3>(bump.expression(), region, resolution);
  // A grading no slope reaches: the envelope leaves h as it is.
  const FieldPtr<3> raw = makeHessianField<3>(u, spacing(bump.c, bump.hMin, bump.hMax, 1e9), "u");
  std::mt19937_64 rng(6);
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec<3> x = test::uniformIn(region, rng);
    worst = std::max(worst, std::abs(raw->value(x) / bump.h(x) - 1));
  }
  std::printf("gaussian bump, raw h: largest relative error %.4f (lattice step %.4f, sigma %.2f)\n", worst,
              1.0 / resolution, bump.sigma);
  EXPECT_LT(worst, 0.03);

  // A grading that the envelope enforces: against the envelope of the closed form over the
  // lattice points, at random lattice points (where the node's value is its envelope value).
  const double alpha = 0.1, step = 1.0 / resolution;
  const FieldPtr<3> f = makeHessianField<3>(u, spacing(bump.c, bump.hMin, bump.hMax, alpha), "u");
  std::vector<Vec<3>> sites;
  std::vector<double> heights;
  for (int i = 0; i <= resolution; ++i)
    for (int j = 0; j <= resolution; ++j)
      for (int k = 0; k <= resolution; ++k) {
        sites.push_back(Vec<3>{{i * step, j * step, k * step}});
        heights.push_back(bump.h(sites.back()));
      }
  std::uniform_int_distribution<std::size_t> pick(0, sites.size() - 1);
  double worstEnvelope = 0;
  int lowered = 0;
  for (int k = 0; k < 200; ++k) {
    const std::size_t q = pick(rng);
    double expected = kInf;
    for (std::size_t j = 0; j < sites.size(); ++j)
      expected = std::min(expected, heights[j] + alpha * distance(sites[q], sites[j]));
    lowered += expected < heights[q] * 0.9;
    worstEnvelope = std::max(worstEnvelope, std::abs(f->value(sites[q]) / expected - 1));
  }
  std::printf("gaussian bump, envelope (grading %.2f): largest relative error %.4f, %d of 200 points lowered by > 10%%\n",
              alpha, worstEnvelope, lowered);
  EXPECT_LT(worstEnvelope, 0.03);
  EXPECT_GT(lowered, 20);  // the envelope is really at work
}

/// A rough u: an oscillation and a sharp bump, so h has steep and flat parts.
const char* kRoughU = "sin(7*x)*cos(5*y)*exp(z) + 3*exp(-((x-0.3)^2 + (y-0.6)^2 + (z-0.4)^2) / 0.01)";

TEST(HessianField, EnvelopeIsExactGradingLipschitzAndNeverAboveTheRawSpacing) {
  const AABB<3> region = cube<3>(0, 1);
  const int resolution = 16;
  const double alpha = 0.25, step = 1.0 / resolution;
  const ScalarLattice<3> u = sampleExpression<3>(kRoughU, region, resolution);
  const FieldPtr<3> raw = makeHessianField<3>(u, spacing(0.2, 0.005, 0.3, 1e9), "u");
  const FieldPtr<3> f = makeHessianField<3>(u, spacing(0.2, 0.005, 0.3, alpha), "u");
  std::vector<Vec<3>> points;
  std::vector<double> rawAt, envelopeAt;
  for (int i = 0; i <= resolution; ++i)
    for (int j = 0; j <= resolution; ++j)
      for (int k = 0; k <= resolution; ++k) {
        points.push_back(Vec<3>{{i * step, j * step, k * step}});
        rawAt.push_back(raw->value(points.back()));
        envelopeAt.push_back(f->value(points.back()));
      }
  // At the lattice points: the exact discrete envelope of the raw values, hence alpha-Lipschitz.
  int wrong = 0, steeper = 0;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::size_t> pick(0, points.size() - 1);
  for (int k = 0; k < 300; ++k) {
    const std::size_t q = pick(rng);
    double expected = kInf;
    for (std::size_t j = 0; j < points.size(); ++j)
      expected = std::min(expected, rawAt[j] + alpha * distance(points[q], points[j]));
    wrong += std::abs(envelopeAt[q] - expected) > 1e-12;
  }
  for (int k = 0; k < 100000; ++k) {
    const std::size_t a = pick(rng), b = pick(rng);
    if (a != b) steeper += std::abs(envelopeAt[a] - envelopeAt[b]) > alpha * distance(points[a], points[b]) + 1e-12;
  }
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(steeper, 0);
  // Between the lattice points: never above the raw spacing (both are interpolated with the same
  // positive weights), slopes within the reported constant, which is between alpha and sqrt(3) alpha.
  int above = 0;
  double steepest = 0;
  for (int k = 0; k < 20000; ++k) {
    const Vec<3> x = test::uniformIn(region, rng);
    above += f->value(x) > raw->value(x) + 1e-15;
    const Vec<3> y = x + 1e-4 * Vec<3>{{std::cos(k), std::sin(k), std::cos(3.0 * k)}};
    steepest = std::max(steepest, std::abs(f->value(x) - f->value(y)) / distance(x, y));
  }
  EXPECT_EQ(above, 0);
  const double reported = f->lipschitz(region);
  std::printf("rough u, envelope grading %.2f: reported Lipschitz constant %.4f, steepest observed slope %.4f\n", alpha,
              reported, steepest);
  EXPECT_LE(steepest, reported);
  EXPECT_GE(reported, alpha * 0.99);
  EXPECT_LE(reported, std::sqrt(3.0) * alpha * (1 + 1e-9));
  expectSoundBoxes<3>(*f, region.expanded(0.1), 8);
  expectSoundBoxes<3>(*raw, region, 9);
}

TEST(HessianField, TwoDimensional) {
  const AABB<2> region{Vec<2>{{0, 0}}, Vec<2>{{2, 1}}};
  const ScalarLattice<2> u = sampleExpression<2>("sin(3*x) * y^3", region, 40);
  const FieldPtr<2> f = makeHessianField<2>(u, spacing(0.1, 0.01, 0.5, 0.2), "u");
  expectSoundBoxes<2>(*f, region.expanded(0.2), 10);
  EXPECT_LE(f->lipschitz(region), std::sqrt(2.0) * 0.2 * (1 + 1e-9));
}

TEST(HessianField, ReadsAVdbGrid) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("wellspaced-vdb-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "u.vdb").string();
  const ScalarLattice<3> u = sampleExpression<3>("x^2 + 100*y^2", AABB<3>{Vec<3>{{0, 0, 0}}, Vec<3>{{1, 1, 0.5}}}, 12);
  writeVdbScalarGrid(u, path, "u");
  const ScalarLattice<3> back = readVdbScalarGrid(path, "");
  EXPECT_EQ(back.dims, u.dims);
  EXPECT_DOUBLE_EQ(back.spacing, u.spacing);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(back.origin[k], u.origin[k], 1e-12);
  EXPECT_EQ(back.values, u.values);
  EXPECT_EQ(readVdbScalarGrid(path, "u").values, u.values);
  const FieldPtr<3> f = makeHessianField<3>(back, spacing(1, 0.01, 1, 0.3), "file");
  EXPECT_NEAR(f->value(Vec<3>{{0.4, 0.4, 0.2}}), 1 / std::sqrt(200.0), 1e-9);
  try {
    readVdbScalarGrid(path, "v");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": the file has no grid named \"v\"");
  }
  EXPECT_THROW(readVdbScalarGrid((dir / "none.vdb").string(), ""), InputError);
  std::filesystem::remove_all(dir);
}

TEST(HessianField, ExpressionAndParameterErrors) {
  const AABB<3> box = cube<3>(0, 1);
  try {
    sampleExpression<3>("x^2 +", box, 8);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "expected an expression in x, y, z, got \"x^2 +\" (Unexpected end of expression at position 6)");
  }
  try {
    sampleExpression<3>("sqrt(x - 2)", box, 8);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "u is not finite at [-0.125, -0.125, -0.125]: got NaN");
  }
  try {
    sampleExpression<2>("x + z", cube<2>(0, 1), 8);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "expected an expression in x, y, got \"x + z\" (Unexpected token \"z\" found at position 4.)");
  }
  EXPECT_THROW(sampleExpression<3>("x", box, 1), std::invalid_argument);
  EXPECT_THROW(sampleExpression<3>("x", box, 1000), std::invalid_argument);  // over kMaxLatticePoints
  const ScalarLattice<3> u = sampleExpression<3>("x", box, 4);
  EXPECT_THROW(makeHessianField<3>(u, spacing(0, 0.1, 1, 0.3), ""), std::invalid_argument);
  EXPECT_THROW(makeHessianField<3>(u, spacing(1, 0.1, 0.05, 0.3), ""), std::invalid_argument);
  EXPECT_THROW(makeHessianField<3>(u, spacing(1, 0.1, 1, -1), ""), std::invalid_argument);
  EXPECT_EQ(makeHessianField<3>(u, spacing(1, 0.1, 1, 0.3), "u \"x\"")->describe(),
            "hessian(u \"x\", c 1, h_min 0.1, h_max 1, grading 0.3, lattice 5x5x5 from [0, 0, 0] step 0.25)");
}

}  // namespace
}  // namespace wellspaced
