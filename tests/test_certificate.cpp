// The certificate of `wellspaced check` against brute force on small sets: the spacing ratio over
// all pairs, coverage by scanning every point for every probe, and every interior tet's
// radius-edge ratio and dihedral angles from independent formulas (tet_oracle.h); then sets that
// violate the guarantees (nearly coincident points, a hole, points outside) must fail.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "tet_oracle.h"
#include "wellspaced/certificate.h"
#include "wellspaced/poisson.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

using test::P3;

/// A ball minus a box, graded around a point: g = scale * min(0.2, max(0.04, 0.5 |x - p|)),
/// alpha 0.5 > beta 0.4, so scale = 0.8 and alpha_g = 0.4.
const char* kScene = R"({"domain": {"difference": [{"sphere": {"center": [0,0,0], "radius": 0.5}},
                                                    {"box": {"min": [0.2,-1,-1], "max": [1,1,1]}}]},
                         "spacing": {"min": [{"constant": 0.2},
                                             {"point": {"at": [-0.2,0,0], "size": 0.04, "grading": 0.5}}]},
                         "generator": {"seed": 5}})";

double analyticG(const P3& x) {
  const double d = test::dist(x, {-0.2, 0, 0});
  return 0.8 * std::min(0.2, std::max(0.04, 0.5 * d));
}

/// Everything the certificate reports, recomputed by brute force.
struct Oracle {
  double spacingRatio = 2;
  std::uint64_t conflicting = 0, outside = 0, addable = 0;
  double coverage = 0;
  std::uint64_t interior = 0, slivers = 0;
  double medianRe = 0, p99Re = 0, maxRe = 0, minDihedral = 0, p1Dihedral = 0;
  int maxDegree = 0;
};

Oracle bruteForce(const Scene& scene, const std::vector<Point3>& pts, const std::vector<Point3>& probes) {
  const CsgDomain<3>& domain = *scene.geometry3.domain;
  Oracle o;
  std::vector<double> g(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    g[i] = analyticG(pts[i]);
    o.outside += !domain.contains(Vec<3>{pts[i]});
  }
  for (std::size_t i = 0; i < pts.size(); ++i) {
    bool conflict = false;
    for (std::size_t j = 0; j < pts.size(); ++j) {
      if (i == j) continue;
      const double r = test::dist(pts[i], pts[j]) / std::min(g[i], g[j]);
      o.spacingRatio = std::min(o.spacingRatio, r);
      conflict = conflict || r < 1;
    }
    o.conflicting += conflict;
  }
  for (const P3& x : probes) {
    double nearest = std::numeric_limits<double>::infinity();
    bool conflict = false;
    for (std::size_t j = 0; j < pts.size(); ++j) {
      const double d = test::dist(x, pts[j]);
      nearest = std::min(nearest, d);
      conflict = conflict || d < std::min(analyticG(x), g[j]);
    }
    o.coverage = std::max(o.coverage, nearest / analyticG(x));
    o.addable += !conflict;
  }
  const TetMesh dt = delaunayTetrahedralize(pts, 1);
  std::vector<double> re, dihedral;
  std::vector<std::set<int>> neighbours(pts.size());
  for (const auto& t : dt.tets) {
    const std::array<P3, 4> c{pts[t[0]], pts[t[1]], pts[t[2]], pts[t[3]]};
    const P3 center = test::circumcenterByCramer(c[0], c[1], c[2], c[3]);
    const double radius = test::dist(center, c[0]);
    if (domain.contains(Vec<3>{center}))  // the restricted mesh, for the degree
      for (int a : t)
        for (int b : t)
          if (a != b) neighbours[a].insert(b);
    if (-domain.signedBound(Vec<3>{center}) < radius) continue;
    re.push_back(radius / test::smallestEdge(c));
    dihedral.push_back(test::smallestDihedral(c));
    o.slivers += dihedral.back() < 5;
  }
  for (const auto& n : neighbours) o.maxDegree = std::max(o.maxDegree, int(n.size()));
  o.interior = re.size();
  if (!re.empty()) {
    o.medianRe = test::nearestRank(re, 50);
    o.p99Re = test::nearestRank(re, 99);
    o.maxRe = *std::max_element(re.begin(), re.end());
    o.minDihedral = *std::min_element(dihedral.begin(), dihedral.end());
    o.p1Dihedral = test::nearestRank(dihedral, 1);
  }
  return o;
}

class CertificateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    scene_ = parseScene(kScene, "graded.json");
    prepared_ = prepareSpacing(scene_, {});
    seeds_ = generate(scene_, {}).points;
    ASSERT_GT(seeds_.size(), 300u);
    ASSERT_LT(seeds_.size(), 3000u);
    options_.probes = 4000;
    options_.coverage = CoverageRegion::Interior;
  }
  Certificate certifyAndCompare(const std::vector<Point3>& pts) {
    const Certificate c = certify(scene_, prepared_, pts, options_);
    const std::vector<Point3> probes = coverageProbes(scene_, prepared_, options_.probes, options_);
    const Oracle o = bruteForce(scene_, pts, probes);
    EXPECT_EQ(c.points, pts.size());
    EXPECT_EQ(c.outside, o.outside);
    EXPECT_NEAR(c.spacingRatio, o.spacingRatio, 1e-12);
    EXPECT_EQ(c.conflictingPoints, o.conflicting);
    EXPECT_EQ(c.probes, probes.size());
    EXPECT_NEAR(c.coverage, o.coverage, 1e-12);
    EXPECT_EQ(c.addableProbes, o.addable);
    EXPECT_EQ(c.quality.interiorTets, o.interior);
    EXPECT_NEAR(c.quality.radiusEdgeMedian, o.medianRe, 1e-9);
    EXPECT_NEAR(c.quality.radiusEdgeP99, o.p99Re, 1e-9);
    EXPECT_NEAR(c.quality.radiusEdgeMax, o.maxRe, 1e-6 * o.maxRe);  // relative: ill-conditioned when huge
    // The worst tet: its vertices' shortest edge, and the circumsphere through all four.
    const auto& w = c.quality.worstTet;
    double shortest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 4; ++i)
      for (int k = i + 1; k < 4; ++k) shortest = std::min(shortest, test::dist(pts[w.vertices[i]], pts[w.vertices[k]]));
    EXPECT_DOUBLE_EQ(w.shortestEdge, shortest);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(test::dist(pts[w.vertices[i]], w.circumcenter), w.circumradius, 1e-9 * w.circumradius);
    EXPECT_DOUBLE_EQ(w.circumradius / w.shortestEdge, c.quality.radiusEdgeMax);
    // acos (the oracle) loses precision near 0 degrees: 1e-5 degrees covers it.
    EXPECT_NEAR(c.quality.dihedralMin, o.minDihedral, 1e-5);
    EXPECT_NEAR(c.quality.dihedralP1, o.p1Dihedral, 1e-5);
    EXPECT_EQ(c.quality.slivers, o.slivers);
    EXPECT_EQ(c.quality.maxDegree, o.maxDegree);
    return c;
  }
  Scene scene_;
  Report prepared_;
  std::vector<Point3> seeds_;
  CertificateOptions options_;
};

TEST_F(CertificateTest, ProbesAreTheDocumentedInteriorHaltonPoints) {
  const std::vector<Point3> probes = coverageProbes(scene_, prepared_, 500, options_);
  ASSERT_EQ(probes.size(), 500u);
  for (const P3& x : probes) EXPECT_GE(-scene_.geometry3.domain->signedBound(Vec<3>{x}), 2.5 * analyticG(x));
  // Everywhere: in the domain, many of them near its boundary.
  CertificateOptions everywhere = options_;
  everywhere.coverage = CoverageRegion::Everywhere;
  const std::vector<Point3> all = coverageProbes(scene_, prepared_, 2000, everywhere);
  std::size_t nearBoundary = 0;
  for (const P3& x : all) {
    EXPECT_TRUE(scene_.geometry3.domain->contains(Vec<3>{x}));
    nearBoundary += -scene_.geometry3.domain->signedBound(Vec<3>{x}) < 2.5 * analyticG(x);
  }
  EXPECT_GT(nearBoundary, 500u);
  EXPECT_EQ(coverageProbes(scene_, prepared_, 500, options_), probes);  // deterministic
}

TEST_F(CertificateTest, GeneratedSetEqualsBruteForceAndPasses) {
  const Certificate c = certifyAndCompare(seeds_);
  EXPECT_DOUBLE_EQ(c.alphaG, 0.4);
  EXPECT_DOUBLE_EQ(c.delta, 2.4);
  EXPECT_DOUBLE_EQ(c.theorem4Bound, 1 / 0.6);
  EXPECT_DOUBLE_EQ(c.lemma7Bound, 2.4 / (1 - 0.4 * 2.4));
  EXPECT_GE(c.spacingRatio, 1);
  EXPECT_GT(c.quality.interiorTets, 200u);
  EXPECT_TRUE(c.insideOk && c.spacingOk && c.coverageOk && c.radiusEdgeOk);
  EXPECT_TRUE(c.passed) << certificateToText(c, "seeds");
  EXPECT_EQ(certificateFailures(c), "");
}

TEST_F(CertificateTest, PoissonSetEqualsBruteForceAndFails) {
  const SeedSet poisson = poissonSample(scene_, prepared_, seeds_.size(), 9);
  ASSERT_EQ(poisson.points.size(), seeds_.size());
  const Certificate c = certifyAndCompare(poisson.points);
  EXPECT_FALSE(c.spacingOk);
  EXPECT_GT(c.conflictingPoints, seeds_.size() / 4);
  EXPECT_LT(c.spacingRatio, 0.2);
  EXPECT_FALSE(c.passed);
}

TEST_F(CertificateTest, NearlyCoincidentPointsFailSpacingAndRadiusEdge) {
  // A twin of the seed nearest to the point feature, deep in the interior.
  std::vector<Point3> pts = seeds_;
  int twin = 0;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (test::dist(pts[i], {-0.2, 0, 0}) < test::dist(pts[twin], {-0.2, 0, 0})) twin = int(i);
  const Point3 p = pts[twin];
  pts.push_back({p[0] + 1e-9, p[1], p[2]});
  const Certificate c = certifyAndCompare(pts);
  EXPECT_FALSE(c.spacingOk);
  EXPECT_EQ(c.conflictingPoints, 2u);
  EXPECT_EQ(c.closestPair, (std::array<int, 2>{twin, int(pts.size()) - 1}));
  EXPECT_NEAR(c.spacingRatio, 1e-9 / analyticG(p), 1e-12);
  EXPECT_TRUE(c.insideOk && c.coverageOk);
  // The tets at the 1e-9 edge have radius-edge ratios near 10^7.
  EXPECT_GT(c.quality.radiusEdgeMax, 1e6);
  EXPECT_FALSE(c.radiusEdgeOk);
  EXPECT_FALSE(c.passed);
  EXPECT_EQ(certificateFailures(c).rfind("spacing: 2 points in conflict", 0), 0u) << certificateFailures(c);
  EXPECT_NE(certificateFailures(c).find("; radius-edge: max "), std::string::npos) << certificateFailures(c);
}

TEST_F(CertificateTest, HoleFailsCoverage) {
  // Remove every seed within 0.15 of the point feature, where g is 0.032: a hole of about 5 g.
  const P3 hole{-0.2, 0, 0};
  std::vector<Point3> pts;
  for (const auto& p : seeds_)
    if (test::dist(p, hole) > 0.15) pts.push_back(p);
  ASSERT_LT(pts.size(), seeds_.size());
  const Certificate c = certifyAndCompare(pts);
  EXPECT_TRUE(c.spacingOk && c.insideOk);
  EXPECT_FALSE(c.coverageOk);
  EXPECT_GT(c.coverage, c.delta);
  EXPECT_LT(test::dist(c.worstProbe, hole), 0.15);
  EXPECT_FALSE(c.passed);
  EXPECT_EQ(certificateFailures(c).rfind("coverage: delta ", 0), 0u) << certificateFailures(c);
}

TEST_F(CertificateTest, PointsOutsideTheDomainFail) {
  std::vector<Point3> pts = seeds_;
  pts.push_back({0.45, 0, 0});  // in the removed box
  const Certificate c = certifyAndCompare(pts);
  EXPECT_EQ(c.outside, 1u);
  EXPECT_FALSE(c.insideOk);
  EXPECT_FALSE(c.passed);
}

TEST_F(CertificateTest, EmptyAndTinySetsAreCertifiedWithoutCrashing) {
  for (std::size_t n : {0, 1, 3}) {
    const std::vector<Point3> pts(seeds_.begin(), seeds_.begin() + n);
    const Certificate c = certify(scene_, prepared_, pts, options_);
    EXPECT_EQ(c.quality.tets, 0u);
    EXPECT_FALSE(c.coverageOk);
    EXPECT_FALSE(c.passed);
    EXPECT_NO_THROW(certificateToJson(c));
  }
}

TEST_F(CertificateTest, SameCertificateForAnyThreadCount) {
  CertificateOptions one = options_, two = options_;
  one.threads = 1;
  two.threads = 2;
  const SeedSet poisson = poissonSample(scene_, prepared_, seeds_.size(), 3);
  for (const std::vector<Point3>& pts : {seeds_, poisson.points}) {
    const Certificate a = certify(scene_, prepared_, pts, one), b = certify(scene_, prepared_, pts, two);
    auto withoutTimes = [](const Certificate& c) {
      nlohmann::json j = nlohmann::json::parse(certificateToJson(c));
      j.erase("seconds");
      return j;
    };
    EXPECT_EQ(withoutTimes(a), withoutTimes(b));
  }
}

TEST(Poisson, UniformInTheDomainAndDeterministic) {
  Scene scene = parseScene(kScene, "graded.json");
  const Report prepared = prepareSpacing(scene, {});
  const SeedSet a = poissonSample(scene, prepared, 20000, 1), b = poissonSample(scene, prepared, 20000, 1);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(poissonSample(scene, prepared, 100, 2).points[0], a.points[0]);
  // Inside, and uniform: the share in the half-ball x < 0 is its share of the volume.
  const double ball = 4 * M_PI / 3 * 0.125;
  const double capBeyond02 = M_PI * 0.3 * 0.3 * (3 * 0.5 - 0.3) / 3;  // the cap x > 0.2 that the box removes
  const double volume = ball - capBeyond02;
  std::size_t left = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_TRUE(scene.geometry3.domain->contains(Vec<3>{a.points[i]}));
    EXPECT_DOUBLE_EQ(a.spacing[i], analyticG(a.points[i]));
    left += a.points[i][0] < 0;
  }
  const double expected = ball / 2 / volume, share = double(left) / double(a.points.size());
  EXPECT_NEAR(share, expected, 4 * std::sqrt(expected * (1 - expected) / double(a.points.size())));
}

}  // namespace
}  // namespace wellspaced
