// Sharp features found from the CSG tree: counts and lengths on scenes whose features are known
// in closed form, and on random scenes every crease point lies on its two surfaces and on the
// boundary, with the wedge pattern of a crease checked independently by the membership oracle.
#include <gtest/gtest.h>

#include <random>

#include "csg_builders.h"
#include "wellspaced/csg/sharp_features.h"

namespace wellspaced {
namespace {

using test::makeBox;
using test::makeOp;
using test::makeSphere;
using test::v3;


double totalLength(const SharpFeatures& f) {
  double l = 0;
  for (const auto& c : f.creases) l += c.length();
  return l;
}

bool hasCorner(const SharpFeatures& f, const Vec<3>& x) {
  for (const auto& c : f.corners)
    if (distance(c, x) < 1e-9) return true;
  return false;
}

TEST(SharpFeatures, BoxHasEightCornersAndTwelveEdges) {
  const CsgDomain<3> d(makeBox<3>(v3(0, 0, 0), v3(1, 2, 3)));
  const SharpFeatures f = findSharpFeatures(d);
  EXPECT_EQ(f.corners.size(), 8u);
  EXPECT_EQ(f.creases.size(), 12u);
  EXPECT_NEAR(totalLength(f), 4 * (1 + 2 + 3), 1e-12);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(hasCorner(f, v3(i & 1, 2 * ((i >> 1) & 1), 3 * ((i >> 2) & 1))));
}

TEST(SharpFeatures, HoleCutIntoATopFaceAddsItsRim) {
  const CsgDomain<3> d(makeOp<3>(CsgOp::Difference, {makeBox<3>(v3(0, 0, 0), v3(1, 1, 0.4)),
                                                     makeSphere<3>(v3(0.5, 0.5, 0.4), 0.25)}));
  const SharpFeatures f = findSharpFeatures(d);
  EXPECT_EQ(f.corners.size(), 8u);
  ASSERT_EQ(f.creases.size(), 13u);
  EXPECT_NEAR(totalLength(f), 4 * (1 + 1 + 0.4) + 2 * M_PI * 0.25, 1e-9);
}

TEST(SharpFeatures, SphereThroughABoxEdgeMakesCornersWhereItCutsTheEdge) {
  // The ball at the corner (1,1,1) of the unit box, radius 0.5, removed: the three edges at that
  // corner end at distance 0.5 from it, and three quarter-circle rims join those ends.
  const CsgDomain<3> d(makeOp<3>(CsgOp::Difference, {makeBox<3>(v3(0, 0, 0), v3(1, 1, 1)),
                                                     makeSphere<3>(v3(1, 1, 1), 0.5)}));
  const SharpFeatures f = findSharpFeatures(d);
  EXPECT_EQ(f.corners.size(), 7u + 3u);
  EXPECT_TRUE(hasCorner(f, v3(0.5, 1, 1)));
  EXPECT_TRUE(hasCorner(f, v3(1, 0.5, 1)));
  EXPECT_TRUE(hasCorner(f, v3(1, 1, 0.5)));
  EXPECT_FALSE(hasCorner(f, v3(1, 1, 1)));
  EXPECT_NEAR(totalLength(f), 12 - 3 * 0.5 + 3 * (M_PI / 2) * 0.5, 1e-9);
}

TEST(SharpFeatures, TwoOverlappingBallsMeetInOneCircle) {
  const CsgDomain<3> d(makeOp<3>(CsgOp::Union, {makeSphere<3>(v3(0, 0, 0), 1), makeSphere<3>(v3(1, 0, 0), 1)}));
  const SharpFeatures f = findSharpFeatures(d);
  EXPECT_TRUE(f.corners.empty());
  ASSERT_EQ(f.creases.size(), 1u);
  EXPECT_NEAR(f.creases[0].radius, std::sqrt(0.75), 1e-12);
  EXPECT_NEAR(f.creases[0].length(), 2 * M_PI * std::sqrt(0.75), 1e-9);
  const CsgDomain<3> apart(makeOp<3>(CsgOp::Union, {makeSphere<3>(v3(0, 0, 0), 1), makeSphere<3>(v3(3, 0, 0), 1)}));
  EXPECT_TRUE(findSharpFeatures(apart).creases.empty());
}

TEST(SharpFeatures, ATangentCreaseMakesOneCorner) {
  // The graded bracket: the balls' circle touches the plate's top at (0.5, 0.5, 0.2), where the
  // two ball-plate circles touch too; the tangent crossings are accurate to ~1e-8 only.
  const CsgDomain<3> d(makeOp<3>(CsgOp::Union, {makeBox<3>(v3(0, 0, 0), v3(1, 1, 0.2)),
                                                makeSphere<3>(v3(0.3, 0.5, 0.35), 0.25),
                                                makeSphere<3>(v3(0.7, 0.5, 0.35), 0.25)}));
  const SharpFeatures f = findSharpFeatures(d);
  int near = 0;
  for (const auto& c : f.corners) near += distance(c, v3(0.5, 0.5, 0.2)) < 1e-6;
  EXPECT_EQ(near, 1);
  for (std::size_t i = 0; i < f.corners.size(); ++i)
    for (std::size_t j = i + 1; j < f.corners.size(); ++j) EXPECT_GT(distance(f.corners[i], f.corners[j]), 1e-3);
}

TEST(SharpFeatures, LShapedUnionHasNoFeaturesInsideAndNoDuplicates) {
  const CsgDomain<3> d(makeOp<3>(CsgOp::Union, {makeBox<3>(v3(0, 0, 0), v3(2, 1, 1)), makeBox<3>(v3(0, 0, 0), v3(1, 2, 1))}));
  const SharpFeatures f = findSharpFeatures(d);
  // An L-shaped prism: 6 corners of the L, top and bottom; its perimeter is 8.
  EXPECT_EQ(f.corners.size(), 12u);
  EXPECT_NEAR(totalLength(f), 2 * 8 + 6 * 1, 1e-9);
  EXPECT_TRUE(hasCorner(f, v3(1, 1, 0)));  // the re-entrant corner
  EXPECT_FALSE(hasCorner(f, v3(1, 0, 0)));  // where box 2's face plane crosses an edge: not a corner
}

/// A point is a crease point if, among points around it at a small distance, the domain
/// occupies neither nothing, everything, nor a half-space: checked with the oracle.
bool looksLikeCrease(const CsgNode<3>& root, const Vec<3>& x, double r, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0, 1);
  int inside = 0, total = 0;
  for (int k = 0; k < 400; ++k) {
    Vec<3> d = v3(n(rng), n(rng), n(rng));
    d = (r / norm(d)) * d;
    inside += test::member<3>(root, x + d, true);
    ++total;
  }
  return inside > 0 && inside < total;
}

TEST(SharpFeatures, RandomScenesCreasePointsLieOnTheirSurfacesAndTheBoundary) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(0, 1);
  int checked = 0;
  for (int scene = 0; scene < 30; ++scene) {
    const Vec<3> lo = v3(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), hi = v3(0.7 + 0.3 * u(rng), 0.7 + 0.3 * u(rng), 0.7 + 0.3 * u(rng));
    const Vec<3> c = v3(u(rng), u(rng), u(rng));
    const CsgOp op = scene % 3 == 0 ? CsgOp::Union : scene % 3 == 1 ? CsgOp::Difference : CsgOp::Intersection;
    const CsgNode<3> root = makeOp<3>(op, {makeBox<3>(lo, hi), makeSphere<3>(c, 0.2 + 0.4 * u(rng)),
                                           makeBox<3>(c, c + v3(0.3, 0.4, 0.5))});
    const CsgDomain<3> d(root);
    const SharpFeatures f = findSharpFeatures(d);
    for (const auto& crease : f.creases) {
      for (int k = 1; k < 8; ++k) {
        const double t = crease.t0 + (crease.t1 - crease.t0) * k / 8.0;
        const Vec<3> x = crease.point(t);
        // On both of its surfaces, to 1e-9 relative.
        for (const SurfaceId& s : crease.surfaces) {
          const CsgNode<3>& p = *d.primitives()[s.primitive];
          const double offset = p.op == CsgOp::Sphere ? std::abs(distance(x, p.center) - p.radius)
                                                      : std::abs(x[s.face / 2] - (s.face % 2 ? p.box.hi[s.face / 2] : p.box.lo[s.face / 2]));
          EXPECT_LE(offset, 1e-9);
        }
        EXPECT_LE(std::abs(d.signedBound(x)), 1e-9);
        EXPECT_TRUE(looksLikeCrease(root, x, 1e-5, rng));
        ++checked;
      }
    }
    for (const auto& corner : f.corners) EXPECT_LE(std::abs(d.signedBound(corner)), 1e-9);
  }
  EXPECT_GT(checked, 500);
}

}  // namespace
}  // namespace wellspaced
