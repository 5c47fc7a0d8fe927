// Tests of the analytic CSG (csg_tree.h) against independent brute-force predicates, in 2D and 3D.
#include <gtest/gtest.h>

#include "csg_builders.h"

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "wellspaced/csg/csg_tree.h"

namespace wellspaced {
namespace {

using test::makeBox;
using test::makeOp;
using test::makeSphere;
using test::member;

// ---------------------------------------------------------------------------------------------
// Construction helpers

template <int D>
Vec<D> randomPoint(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Vec<D> p;
  for (int i = 0; i < D; ++i) p[i] = u(rng);
  return p;
}

/// Random primitive inside [-1, 1]^D.
template <int D>
CsgNode<D> randomPrimitive(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  if (u(rng) < 0.5) {
    const Vec<D> c = randomPoint<D>(rng, -0.6, 0.6);
    return makeSphere<D>(c, 0.15 + 0.45 * u(rng));
  }
  Vec<D> lo, hi;
  for (int i = 0; i < D; ++i) {
    const double a = -1 + 1.6 * u(rng), w = 0.1 + 0.8 * u(rng);
    lo[i] = a;
    hi[i] = std::min(1.0, a + w);
  }
  return makeBox<D>(lo, hi);
}

/// Random CSG expression of the given depth (operators with 2 or 3 operands).
template <int D>
CsgNode<D> randomTree(std::mt19937_64& rng, int depth) {
  std::uniform_int_distribution<int> pick(0, 2), arity(2, 3);
  if (depth == 0) return randomPrimitive<D>(rng);
  const CsgOp ops[] = {CsgOp::Union, CsgOp::Intersection, CsgOp::Difference};
  std::vector<CsgNode<D>> children;
  const int k = arity(rng);
  for (int i = 0; i < k; ++i) children.push_back(randomTree<D>(rng, i == 0 ? depth - 1 : depth / 2));
  return makeOp<D>(ops[pick(rng)], std::move(children));
}

// ---------------------------------------------------------------------------------------------
// Independent references

/// Membership without signed distances. closed: the closed set the CSG defines (sign <= 0);

/// Exact signed distance of a single primitive, computed independently of csg_tree.cpp.
template <int D>
double exactPrimitiveDistance(const CsgNode<D>& p, const Vec<D>& x) {
  if (p.op == CsgOp::Sphere) {
    double s = 0;
    for (int i = 0; i < D; ++i) s += (x[i] - p.center[i]) * (x[i] - p.center[i]);
    return std::sqrt(s) - p.radius;
  }
  bool inside = true;
  for (int i = 0; i < D; ++i) inside = inside && x[i] >= p.box.lo[i] && x[i] <= p.box.hi[i];
  if (inside) {
    double m = std::numeric_limits<double>::infinity();
    for (int i = 0; i < D; ++i) m = std::min({m, x[i] - p.box.lo[i], p.box.hi[i] - x[i]});
    return -m;
  }
  // Outside: distance to the nearest point of the box (clamp).
  Vec<D> q;
  for (int i = 0; i < D; ++i) q[i] = std::clamp(x[i], p.box.lo[i], p.box.hi[i]);
  double s = 0;
  for (int i = 0; i < D; ++i) s += (x[i] - q[i]) * (x[i] - q[i]);
  return std::sqrt(s);
}

template <int D>
void collect(const CsgNode<D>& n, std::vector<const CsgNode<D>*>& out) {
  if (n.op == CsgOp::Box || n.op == CsgOp::Sphere) {
    out.push_back(&n);
    return;
  }
  for (const auto& c : n.children) collect(c, out);
}

/// Points of the primitives' surfaces (spacing about h) with their outward normals.
template <int D>
void samplePrimitiveSurface(const CsgNode<D>& p, double h,
                            const std::function<void(const Vec<D>&, const Vec<D>&)>& emit) {
  if (p.op == CsgOp::Sphere) {
    if constexpr (D == 2) {
      const int n = std::max(16, int(std::ceil(2 * M_PI * p.radius / h)));
      for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * (i + 0.5) / n;
        const Vec<2> u{{std::cos(t), std::sin(t)}};
        emit(p.center + p.radius * u, u);
      }
    } else {
      // Fibonacci sphere.
      const int n = std::max(64, int(std::ceil(4 * M_PI * p.radius * p.radius / (h * h))));
      const double golden = M_PI * (3 - std::sqrt(5.0));
      for (int i = 0; i < n; ++i) {
        const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), t = golden * i;
        const Vec<3> u{{r * std::cos(t), r * std::sin(t), z}};
        Vec<D> pt, nn;
        for (int k = 0; k < D; ++k) {
          nn[k] = u[k];
          pt[k] = p.center[k] + p.radius * u[k];
        }
        emit(pt, nn);
      }
    }
    return;
  }
  // Box: a grid on each face.
  const Vec<D> e = p.box.extent();
  for (int axis = 0; axis < D; ++axis) {
    for (int side = 0; side < 2; ++side) {
      int counts[D];
      long total = 1;
      for (int k = 0; k < D; ++k) {
        counts[k] = k == axis ? 1 : std::max(2, int(std::ceil(e[k] / h)) + 1);
        total *= counts[k];
      }
      for (long idx = 0; idx < total; ++idx) {
        long rem = idx;
        Vec<D> pt, nn;
        for (int k = 0; k < D; ++k) {
          const int c = int(rem % counts[k]);
          rem /= counts[k];
          pt[k] = k == axis ? (side ? p.box.hi[k] : p.box.lo[k])
                            : p.box.lo[k] + e[k] * c / (counts[k] - 1);
          nn[k] = k == axis ? (side ? 1.0 : -1.0) : 0.0;
        }
        emit(pt, nn);
      }
    }
  }
}

/// Points of the domain's boundary: primitive surface samples where membership changes across
/// the surface (checked with the brute-force predicate).
template <int D>
std::vector<Vec<D>> sampleBoundary(const CsgNode<D>& root, double h) {
  std::vector<const CsgNode<D>*> prims;
  collect(root, prims);
  std::vector<Vec<D>> out;
  const double eps = 1e-7;
  for (const auto* p : prims) {
    samplePrimitiveSurface<D>(*p, h, [&](const Vec<D>& x, const Vec<D>& nrm) {
      if (member(root, x + eps * nrm, true) != member(root, x - eps * nrm, true)) out.push_back(x);
    });
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Tests, typed on the dimension

template <typename T>
class CsgTest : public ::testing::Test {};
template <int D>
struct Dim {
  static constexpr int value = D;
};
using Dims = ::testing::Types<Dim<2>, Dim<3>>;
TYPED_TEST_SUITE(CsgTest, Dims);

TYPED_TEST(CsgTest, PrimitivesHaveExactSignedDistance) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(11 + D);
  for (int t = 0; t < 50; ++t) {
    const CsgDomain<D> dom(randomPrimitive<D>(rng));
    const CsgNode<D>& p = dom.root();
    for (int i = 0; i < 400; ++i) {
      const Vec<D> x = randomPoint<D>(rng, -1.5, 1.5);
      const double exact = exactPrimitiveDistance(p, x);
      EXPECT_NEAR(dom.signedBound(x), exact, 1e-12);
      EXPECT_NEAR(primitiveSignedDistance(p, x), exact, 1e-12);
      EXPECT_EQ(dom.contains(x), member(p, x, true));
    }
  }
}

TYPED_TEST(CsgTest, SignedBoundsAreSignedBoundPointByPoint) {
  // Random trees of every operator, batches of random points (and points on the primitives'
  // faces, where the box distance switches branches): the same values to the bit.
  constexpr int D = TypeParam::value;
  constexpr int n = CsgDomain<D>::kBatch;
  std::mt19937_64 rng(31 + D);
  for (int t = 0; t < 200; ++t) {
    const CsgDomain<D> dom(randomTree<D>(rng, 1 + t % 4));
    for (int b = 0; b < 20; ++b) {
      typename CsgDomain<D>::Batch x;
      for (Vec<D>& p : x) p = randomPoint<D>(rng, -1.2, 1.2);
      if (dom.primitives().front()->op == CsgOp::Box) x[0][0] = dom.primitives().front()->box.lo[0];
      std::array<double, n> values;
      dom.signedBounds(x, values);
      for (int i = 0; i < n; ++i)
        ASSERT_EQ(values[std::size_t(i)], dom.signedBound(x[std::size_t(i)])) << "tree " << t << " point " << i;
    }
  }
}

TYPED_TEST(CsgTest, ContainsIsSignedBoundAtMostZero) {
  // Random trees of every operator at random points, at points on their primitives' faces and
  // spheres (where the values are 0 or a rounding from it), and a hair off them: contains(x)
  // answers signedBound(x) <= 0 everywhere.
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(57 + D);
  std::uniform_real_distribution<double> u(0, 1);
  int onSurfaces = 0;
  for (int t = 0; t < 300; ++t) {
    const CsgDomain<D> dom(randomTree<D>(rng, t % 5));
    for (int i = 0; i < 400; ++i) {
      Vec<D> x = randomPoint<D>(rng, -1.2, 1.2);
      if (i % 2) {
        const CsgNode<D>& p = *dom.primitives()[rng() % dom.primitives().size()];
        if (p.op == CsgOp::Box) {
          const int axis = int(rng() % D);
          x[axis] = rng() % 2 ? p.box.lo[axis] : p.box.hi[axis];
        } else {
          x = p.center + (p.radius / norm(x - p.center)) * (x - p.center);
        }
        for (int a = 0; a < D; ++a)
          if (i % 4 == 3) x[a] = std::nextafter(x[a], u(rng) < 0.5 ? -2.0 : 2.0);
        ++onSurfaces;
      }
      ASSERT_EQ(dom.contains(x), dom.signedBound(x) <= 0) << "tree " << t << " point " << i;
    }
  }
  EXPECT_GT(onSurfaces, 50000);
}

TYPED_TEST(CsgTest, MembershipMatchesBruteForce) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(23 + D);
  int inside = 0, total = 0;
  for (int t = 0; t < 200; ++t) {
    const CsgNode<D> root = randomTree<D>(rng, 1 + t % 3);
    const CsgDomain<D> dom(root);
    for (int i = 0; i < 500; ++i) {
      const Vec<D> x = randomPoint<D>(rng, -1.2, 1.2);
      const bool expected = member(root, x, true);
      ASSERT_EQ(dom.contains(x), expected) << "tree " << t << " point " << i;
      // The strict sign is the interior.
      ASSERT_EQ(dom.signedBound(x) < 0, member(root, x, false));
      inside += expected;
      ++total;
    }
  }
  // Not vacuous: both outcomes occur often.
  EXPECT_GT(inside, total / 100);
  EXPECT_LT(inside, total - total / 100);
}

TYPED_TEST(CsgTest, HandWrittenOperators) {
  constexpr int D = TypeParam::value;
  const Vec<D> zero = Vec<D>::filled(0), one = Vec<D>::filled(1);
  Vec<D> c1 = Vec<D>::filled(0.5), c2 = Vec<D>::filled(0.5);
  c1[0] = 0.3;
  c2[0] = 0.7;
  const auto box = makeBox<D>(zero, one);
  const auto s1 = makeSphere<D>(c1, 0.3), s2 = makeSphere<D>(c2, 0.3);
  const CsgDomain<D> uni(makeOp<D>(CsgOp::Union, {s1, s2}));
  const CsgDomain<D> inter(makeOp<D>(CsgOp::Intersection, {box, s1}));
  const CsgDomain<D> diff(makeOp<D>(CsgOp::Difference, {box, makeSphere<D>(Vec<D>::filled(0.5), 0.3)}));
  Vec<D> p = Vec<D>::filled(0.5);
  EXPECT_TRUE(uni.contains(p));
  EXPECT_FALSE(diff.contains(p));
  EXPECT_TRUE(inter.contains(p));
  p[0] = 0.05;  // in box and s1, not s2
  EXPECT_TRUE(uni.contains(p));
  EXPECT_TRUE(inter.contains(p));
  EXPECT_TRUE(diff.contains(p));
  p[0] = 0.95;  // in s2 only (and the box)
  EXPECT_TRUE(uni.contains(p));
  EXPECT_FALSE(inter.contains(p));
  p = Vec<D>::filled(0.02);
  EXPECT_FALSE(uni.contains(p));
  EXPECT_TRUE(diff.contains(p));
  // Signed bound of the difference at the center: -(-0.3) clipped by the box: +0.3.
  EXPECT_NEAR(diff.signedBound(Vec<D>::filled(0.5)), 0.3, 1e-12);
  // Boundary points belong to the closed set.
  Vec<D> face = Vec<D>::filled(0.5);
  face[0] = 1.0;
  EXPECT_TRUE(diff.contains(face));
  EXPECT_EQ(diff.signedBound(face), 0.0);
}

TYPED_TEST(CsgTest, SignedBoundIsOneLipschitz) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(37 + D);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 100; ++t) {
    const CsgDomain<D> dom(randomTree<D>(rng, 1 + t % 3));
    for (int i = 0; i < 300; ++i) {
      const Vec<D> x = randomPoint<D>(rng, -1.3, 1.3);
      // Mix of far pairs and very close pairs.
      const double scale = i % 2 ? 1.0 : 1e-3;
      const Vec<D> y = x + scale * randomPoint<D>(rng, -1, 1);
      const double lhs = std::abs(dom.signedBound(x) - dom.signedBound(y));
      ASSERT_LE(lhs, distance(x, y) * (1 + 1e-12) + 1e-14);
    }
  }
}

TYPED_TEST(CsgTest, SignedBoundBelowTrueDistance) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(41 + D);
  // Dense boundary samples are boundary points, so their nearest one is at least the true
  // distance away: |signedBound| <= true distance <= sampled distance.
  const double h = D == 2 ? 2e-4 : 8e-3;
  const int trees = D == 2 ? 30 : 8, points = D == 2 ? 200 : 60;
  int strict = 0;
  for (int t = 0; t < trees; ++t) {
    const CsgNode<D> root = randomTree<D>(rng, 1 + t % 2);
    const CsgDomain<D> dom(root);
    const std::vector<Vec<D>> boundary = sampleBoundary(root, h);
    if (boundary.empty()) continue;
    for (int i = 0; i < points; ++i) {
      const Vec<D> x = randomPoint<D>(rng, -1.2, 1.2);
      double best = std::numeric_limits<double>::infinity();
      for (const auto& b : boundary) best = std::min(best, squaredNorm(b - x));
      best = std::sqrt(best);
      const double sb = std::abs(dom.signedBound(x));
      ASSERT_LE(sb, best + 1e-6) << "tree " << t;
      if (sb < best - 2 * h) ++strict;
    }
  }
  // Unions and differences make the bound strictly conservative somewhere.
  EXPECT_GT(strict, 0);
}

TYPED_TEST(CsgTest, ExactInsideOnlyForIntersectionsAndDifferencesOfUnions) {
  constexpr int D = TypeParam::value;
  const Vec<D> o = Vec<D>::filled(0), one = Vec<D>::filled(1), half = Vec<D>::filled(0.5);
  auto boxNode = [&] { return makeBox<D>(o, one); };
  auto ball = [&] { return makeSphere<D>(half, 0.3); };
  auto exact = [](CsgNode<D> n) { return CsgDomain<D>(std::move(n)).exactInside(); };
  EXPECT_TRUE(exact(boxNode()));
  EXPECT_TRUE(exact(ball()));
  EXPECT_TRUE(exact(makeOp<D>(CsgOp::Difference, {boxNode(), ball()})));
  EXPECT_TRUE(exact(makeOp<D>(CsgOp::Intersection, {boxNode(), ball()})));
  EXPECT_TRUE(exact(makeOp<D>(CsgOp::Difference, {boxNode(), makeOp<D>(CsgOp::Union, {ball(), ball()})})));
  EXPECT_TRUE(exact(makeOp<D>(CsgOp::Difference, {makeOp<D>(CsgOp::Difference, {boxNode(), ball()}), ball()})));
  EXPECT_TRUE(exact(makeOp<D>(CsgOp::Union, {makeOp<D>(CsgOp::Difference, {boxNode(), ball()})})));
  EXPECT_FALSE(exact(makeOp<D>(CsgOp::Union, {boxNode(), ball()})));
  EXPECT_FALSE(exact(makeOp<D>(CsgOp::Difference, {makeOp<D>(CsgOp::Union, {boxNode(), ball()}), ball()})));
  EXPECT_FALSE(exact(makeOp<D>(CsgOp::Difference, {boxNode(), makeOp<D>(CsgOp::Difference, {ball(), ball()})})));
  EXPECT_FALSE(exact(makeOp<D>(CsgOp::Difference, {boxNode(), makeOp<D>(CsgOp::Intersection, {ball(), ball()})})));
}

TYPED_TEST(CsgTest, ExactInsideMeansTheTrueDistanceInside) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(47 + D);
  // The sampled distance exceeds the true one by less than the samples' spacing h.
  const double h = D == 2 ? 2e-4 : 8e-3;
  const int trees = D == 2 ? 120 : 60, points = D == 2 ? 200 : 40;
  int exactTrees = 0, tested = 0;
  for (int t = 0; t < trees; ++t) {
    const CsgNode<D> root = randomTree<D>(rng, 1 + t % 2);
    const CsgDomain<D> dom(root);
    if (!dom.exactInside()) continue;
    const std::vector<Vec<D>> boundary = sampleBoundary(root, h);
    if (boundary.empty()) continue;
    ++exactTrees;
    for (int i = 0, inside = 0; i < 50 * points && inside < points; ++i) {
      const Vec<D> x = randomPoint<D>(rng, -1.2, 1.2);
      if (!member(root, x, true)) continue;
      ++inside;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& b : boundary) best = std::min(best, squaredNorm(b - x));
      ASSERT_NEAR(-dom.signedBound(x), std::sqrt(best), h) << "tree " << t;
      ++tested;
    }
  }
  EXPECT_GT(exactTrees, trees / 8);
  EXPECT_GT(tested, 100);
}

TYPED_TEST(CsgTest, ClassifyIsSound) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(53 + D);
  std::uniform_real_distribution<double> u(0, 1);
  int counts[3] = {0, 0, 0};
  for (int t = 0; t < 100; ++t) {
    const CsgNode<D> root = randomTree<D>(rng, t % 3);
    const CsgDomain<D> dom(root);
    for (int b = 0; b < 100; ++b) {
      const Vec<D> lo = randomPoint<D>(rng, -1.2, 1.1);
      const double w = 0.01 + 0.3 * u(rng) * u(rng);
      AABB<D> box{lo, lo + Vec<D>::filled(w)};
      const BoxClass cls = dom.classify(box);
      ++counts[int(cls)];
      if (cls == BoxClass::Boundary) continue;
      // Corners and random points of the closed box.
      std::vector<Vec<D>> pts;
      for (int corner = 0; corner < (1 << D); ++corner) {
        Vec<D> c;
        for (int k = 0; k < D; ++k) c[k] = (corner >> k) & 1 ? box.hi[k] : box.lo[k];
        pts.push_back(c);
      }
      for (int i = 0; i < 50; ++i) {
        Vec<D> p;
        for (int k = 0; k < D; ++k) p[k] = box.lo[k] + w * u(rng);
        pts.push_back(p);
      }
      for (const auto& p : pts) {
        if (cls == BoxClass::Inside)
          ASSERT_TRUE(member(root, p, true)) << "tree " << t;
        else
          ASSERT_FALSE(member(root, p, true)) << "tree " << t;
      }
    }
  }
  EXPECT_GT(counts[int(BoxClass::Inside)], 30);
  EXPECT_GT(counts[int(BoxClass::Outside)], 100);
  EXPECT_GT(counts[int(BoxClass::Boundary)], 100);
}

TYPED_TEST(CsgTest, BoundsContainDomain) {
  constexpr int D = TypeParam::value;
  std::mt19937_64 rng(67 + D);
  int emptyBounds = 0;
  for (int t = 0; t < 200; ++t) {
    const CsgNode<D> root = randomTree<D>(rng, t % 4);
    const CsgDomain<D> dom(root);
    const AABB<D>& b = dom.bounds();
    if (b.empty()) ++emptyBounds;
    for (int i = 0; i < 500; ++i) {
      const Vec<D> x = randomPoint<D>(rng, -1.3, 1.3);
      if (member(root, x, true)) {
        ASSERT_TRUE(b.contains(x)) << "tree " << t;
      }
    }
  }
  EXPECT_LT(emptyBounds, 200);
}

TYPED_TEST(CsgTest, BoundsOfPrimitivesAreTight) {
  constexpr int D = TypeParam::value;
  Vec<D> c = Vec<D>::filled(0.25);
  const CsgDomain<D> s(makeSphere<D>(c, 0.5));
  EXPECT_EQ(s.bounds().lo, Vec<D>::filled(-0.25));
  EXPECT_EQ(s.bounds().hi, Vec<D>::filled(0.75));
  // Disjoint intersection is provably empty.
  const CsgDomain<D> none(makeOp<D>(
      CsgOp::Intersection, {makeBox<D>(Vec<D>::filled(0), Vec<D>::filled(1)),
                            makeBox<D>(Vec<D>::filled(2), Vec<D>::filled(3))}));
  EXPECT_TRUE(none.bounds().empty());
}

TYPED_TEST(CsgTest, PrimitiveIdsAndMeasure) {
  constexpr int D = TypeParam::value;
  const auto box = makeBox<D>(Vec<D>::filled(0), Vec<D>::filled(2));
  const auto s1 = makeSphere<D>(Vec<D>::filled(1), 0.5);
  const auto s2 = makeSphere<D>(Vec<D>::filled(0), 0.25);
  const CsgDomain<D> dom(
      makeOp<D>(CsgOp::Difference, {box, makeOp<D>(CsgOp::Union, {s1, s2})}));
  ASSERT_EQ(dom.primitives().size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(dom.primitives()[i]->primitiveId, i);
  EXPECT_EQ(dom.primitives()[0]->op, CsgOp::Box);
  EXPECT_EQ(dom.primitives()[1]->radius, 0.5);
  EXPECT_EQ(dom.primitives()[2]->radius, 0.25);
  const double boxMeasure = D == 3 ? 6 * 4.0 : 4 * 2.0;
  const double sphereMeasure = D == 3 ? 4 * M_PI * (0.25 + 0.0625) : 2 * M_PI * 0.75;
  EXPECT_NEAR(dom.boundaryMeasureBound(), boxMeasure + sphereMeasure, 1e-12);
}

}  // namespace
}  // namespace wellspaced
