// Tests of feature-fields: values against independent brute-force references, soundness of box
// bounds and local Lipschitz constants, boundLipschitz, Plummer derivative, boundaryReach, the
// feature_size node on estimates of real domains, and describe(). Random inputs come from
// std::mt19937_64 with explicit seeds.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "csg_builders.h"
#include "wellspaced/csg/voxelize.h"
#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

template <int D>
Vec<D> randVec(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Vec<D> v;
  for (int i = 0; i < D; ++i) v[i] = u(rng);
  return v;
}

template <int D>
Vec<D> randIn(std::mt19937_64& rng, const AABB<D>& b) {
  std::uniform_real_distribution<double> u(0, 1);
  Vec<D> v;
  for (int i = 0; i < D; ++i) v[i] = b.lo[i] + u(rng) * (b.hi[i] - b.lo[i]);
  return v;
}

/// A random box in [-1, 2]^D whose size ranges from tiny to large.
template <int D>
AABB<D> randBox(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double size = std::pow(10.0, -3 + 3.3 * u(rng));
  AABB<D> b;
  for (int i = 0; i < D; ++i) {
    const double e = size * (0.2 + 0.8 * u(rng));
    b.lo[i] = -1 + 3 * u(rng);
    b.hi[i] = b.lo[i] + e;
  }
  return b;
}

template <int D>
Vec<D> corner(const AABB<D>& b, int mask) {
  Vec<D> c;
  for (int i = 0; i < D; ++i) c[i] = (mask >> i) & 1 ? b.hi[i] : b.lo[i];
  return c;
}

using test::v3;
Vec<2> v2(double x, double y) { return Vec<2>{{x, y}}; }

/// A fake boundary: the plane dot(n, x) = offset, distance clamped at reach (1-Lipschitz).
template <int D>
class PlaneDistance final : public BoundaryDistance<D> {
 public:
  PlaneDistance(const Vec<D>& normal, double offset, double reach)
      : n_((1.0 / norm(normal)) * normal), offset_(offset), reach_(reach) {}
  double distance(const Vec<D>& x) const override {
    return std::min(std::abs(dot(n_, x) - offset_), reach_);
  }
  double reach() const override { return reach_; }

 private:
  Vec<D> n_;
  double offset_, reach_;
};

// ---------------------------------------------------------------------------------------------
// Brute-force distance references (dense sampling of the set). Each returns the smallest
// distance to the samples; the caller checks exact <= sampled and sampled <= exact + spacing.

template <int D>
double sampledSegment(const Vec<D>& x, const Vec<D>& a, const Vec<D>& b, int n) {
  double best = kInf;
  for (int i = 0; i <= n; ++i) best = std::min(best, distance(x, a + (double(i) / n) * (b - a)));
  return best;
}

template <int D>
double sampledTriangle(const Vec<D>& x, const std::array<Vec<D>, 3>& v, int n) {
  double best = kInf;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double s = double(i) / n, t = double(j) / n;
      best = std::min(best, distance(x, v[0] + s * (v[1] - v[0]) + t * (v[2] - v[0])));
    }
  return best;
}

double sampledTetrahedron(const Vec<3>& x, const std::array<Vec<3>, 4>& v, int n) {
  double best = kInf;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j)
      for (int k = 0; i + j + k <= n; ++k) {
        const double s = double(i) / n, t = double(j) / n, r = double(k) / n;
        best = std::min(best, distance(x, v[0] + s * (v[1] - v[0]) + t * (v[2] - v[0]) +
                                              r * (v[3] - v[0])));
      }
  return best;
}

double maxEdge(const std::vector<Vec<3>>& v) {
  double m = 0;
  for (size_t i = 0; i < v.size(); ++i)
    for (size_t j = i + 1; j < v.size(); ++j) m = std::max(m, distance(v[i], v[j]));
  return m;
}

/// Features are tested with a negligible size and grading 1, so value() is the distance.
constexpr double kTiny = 1e-300;

// ---------------------------------------------------------------------------------------------
// Values.

TEST(FeatureValue, PointAndMaxWithSize) {
  std::mt19937_64 rng(1);
  for (int k = 0; k < 200; ++k) {
    const Vec<3> p = randVec<3>(rng, -1, 1);
    const double size = std::uniform_real_distribution<double>(0.01, 0.5)(rng);
    const double g = std::uniform_real_distribution<double>(0, 2)(rng);
    auto f = makePointFeature<3>(p, size, g);
    for (int i = 0; i < 5; ++i) {
      const Vec<3> x = randVec<3>(rng, -2, 2);
      const double d = std::sqrt((x[0] - p[0]) * (x[0] - p[0]) + (x[1] - p[1]) * (x[1] - p[1]) +
                                 (x[2] - p[2]) * (x[2] - p[2]));
      EXPECT_NEAR(f->value(x), std::max(size, g * d), 1e-14);
    }
  }
}

TEST(FeatureValue, Point2DAndBox2DMatchReferences) {
  std::mt19937_64 rng(10);
  for (int k = 0; k < 200; ++k) {
    const Vec<2> p = randVec<2>(rng, -1, 1), x = randVec<2>(rng, -2, 2);
    auto f = makePointFeature<2>(p, 0.1, 0.8);
    EXPECT_NEAR(f->value(x), std::max(0.1, 0.8 * std::hypot(x[0] - p[0], x[1] - p[1])), 1e-14);
  }
  for (int k = 0; k < 200; ++k) {
    AABB<2> b;
    b.lo = randVec<2>(rng, -1, 0.5);
    b.hi = b.lo + randVec<2>(rng, 0.05, 1);
    auto f = makeBoxFeature<2>(b, kTiny, 1);
    const Vec<2> x = randVec<2>(rng, -2, 2);
    const int n = 200;
    double s = kInf;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j)
        s = std::min(s, distance(x, v2(b.lo[0] + (b.hi[0] - b.lo[0]) * i / n,
                                       b.lo[1] + (b.hi[1] - b.lo[1]) * j / n)));
    const double e = f->value(x);
    EXPECT_LE(e, s + 1e-12);
    EXPECT_LE(s, e + b.halfDiagonal() / n);
  }
}

TEST(FeatureValue, SegmentMatchesSampling3D2D) {
  std::mt19937_64 rng(2);
  for (int k = 0; k < 300; ++k) {
    const Vec<3> a = randVec<3>(rng, -1, 1), b = randVec<3>(rng, -1, 1);
    auto f = makeSegmentFeature<3>(a, b, kTiny, 1);
    const Vec<3> x = randVec<3>(rng, -2, 2);
    const int n = 4000;
    const double s = sampledSegment(x, a, b, n), e = f->value(x);
    EXPECT_LE(e, s + 1e-12);
    EXPECT_LE(s, e + distance(a, b) / n);
  }
  for (int k = 0; k < 300; ++k) {
    const Vec<2> a = randVec<2>(rng, -1, 1), b = randVec<2>(rng, -1, 1);
    auto f = makeSegmentFeature<2>(a, b, kTiny, 1);
    const Vec<2> x = randVec<2>(rng, -2, 2);
    const int n = 4000;
    const double s = sampledSegment(x, a, b, n), e = f->value(x);
    EXPECT_LE(e, s + 1e-12);
    EXPECT_LE(s, e + distance(a, b) / n);
  }
}

TEST(FeatureValue, DegenerateSegmentIsAPoint) {
  std::mt19937_64 rng(3);
  const Vec<3> a = v3(0.3, -0.2, 0.7);
  auto f = makeSegmentFeature<3>(a, a, kTiny, 1);
  for (int k = 0; k < 100; ++k) {
    const Vec<3> x = randVec<3>(rng, -2, 2);
    EXPECT_NEAR(f->value(x), distance(x, a), 1e-14);
  }
}

TEST(FeatureValue, SphereSurfaceMatchesSampling) {
  std::mt19937_64 rng(4);
  // Fibonacci sphere samples.
  const int n = 40000;
  std::vector<Vec<3>> dirs(n);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z);
    dirs[i] = v3(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  const double spacing = std::sqrt(4 * M_PI / n) * 1.5;  // on the unit sphere
  for (int k = 0; k < 150; ++k) {
    const Vec<3> c = randVec<3>(rng, -1, 1);
    const double radius = std::uniform_real_distribution<double>(0.1, 1)(rng);
    auto f = makeSphereFeature<3>(c, radius, kTiny, 1);
    const Vec<3> x = randVec<3>(rng, -2, 2);
    double s = kInf;
    for (const auto& d : dirs) s = std::min(s, distance(x, c + radius * d));
    const double e = f->value(x);
    EXPECT_LE(e, s + 1e-12);
    EXPECT_LE(s, e + radius * spacing);
  }
  // 2D: the circle.
  for (int k = 0; k < 150; ++k) {
    const Vec<2> c = randVec<2>(rng, -1, 1);
    const double radius = std::uniform_real_distribution<double>(0.1, 1)(rng);
    auto f = makeSphereFeature<2>(c, radius, kTiny, 1);
    const Vec<2> x = randVec<2>(rng, -2, 2);
    double s = kInf;
    const int m = 20000;
    for (int i = 0; i < m; ++i) {
      const double t = 2 * M_PI * i / m;
      s = std::min(s, distance(x, c + radius * v2(std::cos(t), std::sin(t))));
    }
    const double e = f->value(x);
    EXPECT_LE(e, s + 1e-12);
    EXPECT_LE(s, e + radius * 2 * M_PI / m);
  }
}

TEST(FeatureValue, SolidBoxMatchesSampling) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 200; ++k) {
    AABB<3> b;
    b.lo = randVec<3>(rng, -1, 0.5);
    b.hi = b.lo + randVec<3>(rng, 0.05, 1);
    auto f = makeBoxFeature<3>(b, kTiny, 1);
    const Vec<3> x = randVec<3>(rng, -2, 2);
    const int n = 40;
    double s = kInf;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j <= n; ++j)
        for (int l = 0; l <= n; ++l) {
          const Vec<3> q = v3(b.lo[0] + (b.hi[0] - b.lo[0]) * i / n,
                              b.lo[1] + (b.hi[1] - b.lo[1]) * j / n,
                              b.lo[2] + (b.hi[2] - b.lo[2]) * l / n);
          s = std::min(s, distance(x, q));
        }
    const double e = f->value(x);
    EXPECT_LE(e, s + 1e-12);
    EXPECT_LE(s, e + b.halfDiagonal() / n);
    if (b.contains(x)) {
      EXPECT_EQ(e, kTiny);
    }
  }
}

TEST(FeatureValue, TriangleSurface3DMatchesSampling) {
  std::mt19937_64 rng(6);
  const int n = 250;
  for (int k = 0; k < 300; ++k) {
    const std::array<Vec<3>, 3> v{randVec<3>(rng, -1, 1), randVec<3>(rng, -1, 1),
                                  randVec<3>(rng, -1, 1)};
    auto f = makeTriangleFeature<3>(v, kTiny, 1);
    // Half the queries near the triangle's plane, where the face region matters.
    Vec<3> x = randVec<3>(rng, -1.5, 1.5);
    if (k % 2) {
      const double s = std::uniform_real_distribution<double>(0, 1)(rng);
      const double t = std::uniform_real_distribution<double>(0, 1 - s)(rng);
      x = v[0] + s * (v[1] - v[0]) + t * (v[2] - v[0]) + randVec<3>(rng, -0.1, 0.1);
    }
    const double sm = sampledTriangle(x, v, n), e = f->value(x);
    EXPECT_LE(e, sm + 1e-12);
    EXPECT_LE(sm, e + maxEdge({v[0], v[1], v[2]}) / n);
  }
}

TEST(FeatureValue, DegenerateTriangle3DIsItsEdges) {
  std::mt19937_64 rng(7);
  const std::array<Vec<3>, 3> v{v3(0, 0, 0), v3(1, 1, 1), v3(0.25, 0.25, 0.25)};
  auto f = makeTriangleFeature<3>(v, kTiny, 1);
  for (int k = 0; k < 100; ++k) {
    const Vec<3> x = randVec<3>(rng, -1, 2);
    EXPECT_NEAR(f->value(x), sampledSegment(x, v[0], v[1], 20000), 1e-4);
    EXPECT_TRUE(std::isfinite(f->value(x)));
  }
}

TEST(FeatureValue, SolidTriangle2DMatchesSampling) {
  std::mt19937_64 rng(8);
  const int n = 300;
  int inside = 0;
  for (int k = 0; k < 300; ++k) {
    const std::array<Vec<2>, 3> v{randVec<2>(rng, -1, 1), randVec<2>(rng, -1, 1),
                                  randVec<2>(rng, -1, 1)};
    auto f = makeTriangleFeature<2>(v, kTiny, 1);
    const Vec<2> x = randVec<2>(rng, -1.5, 1.5);
    const double sm = sampledTriangle(x, v, n), e = f->value(x);
    double edge = 0;
    for (int i = 0; i < 3; ++i) edge = std::max(edge, distance(v[i], v[(i + 1) % 3]));
    EXPECT_LE(e, sm + 1e-12);
    EXPECT_LE(sm, e + edge / n);
    if (e == kTiny) ++inside;
  }
  EXPECT_GT(inside, 10);  // the solid part is exercised
}

TEST(FeatureValue, SolidTetrahedronMatchesSampling) {
  std::mt19937_64 rng(9);
  const int n = 50;
  int inside = 0;
  for (int k = 0; k < 200; ++k) {
    const std::array<Vec<3>, 4> v{randVec<3>(rng, -1, 1), randVec<3>(rng, -1, 1),
                                  randVec<3>(rng, -1, 1), randVec<3>(rng, -1, 1)};
    auto f = makeTetrahedronFeature(v, kTiny, 1);
    Vec<3> x = randVec<3>(rng, -1.5, 1.5);
    if (k % 3 == 0) x = 0.25 * (v[0] + v[1] + v[2] + v[3]) + randVec<3>(rng, -0.2, 0.2);
    const double sm = sampledTetrahedron(x, v, n), e = f->value(x);
    EXPECT_LE(e, sm + 1e-12);
    EXPECT_LE(sm, e + 1.01 * maxEdge({v[0], v[1], v[2], v[3]}) / n);
    if (e == kTiny) ++inside;
  }
  EXPECT_GT(inside, 10);
  // A flat tetrahedron (coplanar vertices) is its convex hull, a planar polygon.
  const std::array<Vec<3>, 4> flat{v3(0, 0, 0), v3(1, 0, 0), v3(1, 1, 0), v3(0, 1, 0)};
  auto f = makeTetrahedronFeature(flat, kTiny, 1);
  EXPECT_NEAR(f->value(v3(0.5, 0.5, 0.3)), 0.3, 1e-12);
  EXPECT_NEAR(f->value(v3(2, 0.5, 0)), 1, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// A catalogue of nodes for the soundness tests.

template <int D>
struct Case {
  std::string name;
  FieldPtr<D> field;
};

template <int D>
std::vector<Case<D>> catalogue(std::mt19937_64& rng) {
  std::vector<Case<D>> c;
  auto p = [&] { return randVec<D>(rng, -0.5, 1.5); };
  auto dist = std::make_shared<PlaneDistance<D>>(Vec<D>::filled(1.0), 0.7, 0.4);
  c.push_back({"constant", makeConstantField<D>(0.05)});
  c.push_back({"point", makePointFeature<D>(p(), 0.01, 0.7)});
  c.push_back({"segment", makeSegmentFeature<D>(p(), p(), 0.02, 1.3)});
  c.push_back({"sphere", makeSphereFeature<D>(p(), 0.4, 0.01, 0.9)});
  AABB<D> b;
  b.lo = p();
  b.hi = b.lo + randVec<D>(rng, 0.1, 0.6);
  c.push_back({"box", makeBoxFeature<D>(b, 0.03, 0.5)});
  c.push_back({"triangle", makeTriangleFeature<D>({p(), p(), p()}, 0.005, 1)});
  if constexpr (D == 3) c.push_back({"tetrahedron", makeTetrahedronFeature({p(), p(), p(), p()}, 0.02, 0.8)});
  {
    auto f = makeBoundaryFeature<D>(0.01, 0.6);
    f->bindBoundary(dist);
    c.push_back({"boundary", std::move(f)});
  }
  c.push_back({"plummer", makePlummerField<D>(p(), 1000, 0.3)});
  {
    std::vector<FieldPtr<D>> ch;
    ch.push_back(makeConstantField<D>(0.3));
    ch.push_back(makePointFeature<D>(p(), 0.002, 0.3));
    ch.push_back(makeSegmentFeature<D>(p(), p(), 0.01, 1));
    ch.push_back(makeBoundaryFeature<D>(0.01, 1));
    ch.push_back(makePlummerField<D>(p(), 100, 0.5));
    auto m = makeMinField<D>(std::move(ch));
    m->bindBoundary(dist);
    c.push_back({"min", std::move(m)});
  }
  {
    std::vector<FieldPtr<D>> ch;
    ch.push_back(makeConstantField<D>(0.1));
    ch.push_back(makeSphereFeature<D>(p(), 0.3, 0.005, 2));
    auto s = makeScaleField<D>(2.5, makeMinField<D>(std::move(ch)));
    c.push_back({"scale(min)", std::move(s)});
  }
  return c;
}

template <int D>
void checkBounds(uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (int rep = 0; rep < 3; ++rep) {
    for (auto& c : catalogue<D>(rng)) {
      int violations = 0;
      double width = 0;
      for (int k = 0; k < 300; ++k) {
        const AABB<D> box = randBox<D>(rng);
        const Interval iv = c.field->bounds(box);
        ASSERT_LE(iv.lo, iv.hi) << c.name;
        width += iv.hi - iv.lo;
        for (int i = 0; i < 40 + (1 << D); ++i) {
          const Vec<D> x = i < (1 << D) ? corner(box, i) : randIn(rng, box);
          const double v = c.field->value(x);
          if (!(iv.lo <= v && v <= iv.hi)) ++violations;
        }
      }
      EXPECT_EQ(violations, 0) << c.name << " D=" << D;
      EXPECT_TRUE(std::isfinite(width)) << c.name;
    }
  }
}

TEST(Bounds, SoundForAllNodes3D) { checkBounds<3>(11); }
TEST(Bounds, SoundForAllNodes2D) { checkBounds<2>(12); }

/// overBox: the same bounds as bounds(), and a field equal to the whole, to the bit, in the box;
/// under min, over boxes of every size, a single term often enough to show the pruning, and a
/// min of min pruned down to a leaf term.
template <int D>
void checkOverBox(uint64_t seed) {
  std::mt19937_64 rng(seed);
  int pruned = 0, boxes = 0;
  for (int rep = 0; rep < 3; ++rep) {
    auto cases = catalogue<D>(rng);
    {
      std::vector<FieldPtr<D>> inner, outer;
      inner.push_back(makeConstantField<D>(0.2));
      inner.push_back(makePointFeature<D>(randVec<D>(rng, 0, 1), 0.004, 0.5));
      outer.push_back(makeMinField<D>(std::move(inner)));
      outer.push_back(makeSegmentFeature<D>(randVec<D>(rng, 0, 1), randVec<D>(rng, 0, 1), 0.01, 0.4));
      cases.push_back({"min(min)", makeMinField<D>(std::move(outer))});
    }
    for (auto& c : cases) {
      for (int k = 0; k < 300; ++k) {
        const AABB<D> box = randBox<D>(rng);
        const FieldOverBox<D> over = c.field->overBox(box);
        const Interval iv = c.field->bounds(box);
        ASSERT_NE(over.field, nullptr) << c.name;
        EXPECT_EQ(over.bounds.lo, iv.lo) << c.name;
        EXPECT_EQ(over.bounds.hi, iv.hi) << c.name;
        if (c.name.rfind("min", 0) == 0) {
          ++boxes;
          pruned += over.field != c.field.get();
        }
        std::vector<Vec<D>> xs;
        for (int i = 0; i < 40 + (1 << D); ++i) {
          const Vec<D> x = i < (1 << D) ? corner(box, i) : randIn(rng, box);
          ASSERT_EQ(over.field->value(x), c.field->value(x)) << c.name << " D=" << D;
          xs.push_back(x);
        }
        // values(), as the filter draws a leaf's candidates: the same, point by point.
        std::vector<double> values(xs.size());
        over.field->values(xs.data(), xs.size(), values.data());
        for (std::size_t i = 0; i < xs.size(); ++i) ASSERT_EQ(values[i], c.field->value(xs[i])) << c.name << " D=" << D;
      }
    }
  }
  std::printf("overBox D=%d: %d of %d boxes under min pruned\n", D, pruned, boxes);
  EXPECT_GT(pruned, boxes / 10) << "of " << boxes << " boxes under min";
  EXPECT_LT(pruned, boxes) << "of " << boxes << " boxes under min";
}

TEST(OverBox, EqualsTheWholeFieldInTheBox3D) { checkOverBox<3>(13); }
TEST(OverBox, EqualsTheWholeFieldInTheBox2D) { checkOverBox<2>(14); }

TEST(Bounds, ExactWhereEasy) {
  // point: [max(size, g*distanceTo), max(size, g*farthest)]
  AABB<3> box{v3(1, 1, 1), v3(2, 3, 4)};
  auto f = makePointFeature<3>(v3(0, 0, 0), 0.01, 0.5);
  const Interval iv = f->bounds(box);
  EXPECT_NEAR(iv.lo, 0.5 * std::sqrt(3.0), 1e-10);
  EXPECT_NEAR(iv.hi, 0.5 * std::sqrt(4 + 9 + 16.0), 1e-10);
  // solid box feature: gap between boxes, farthest corner.
  auto g = makeBoxFeature<3>(AABB<3>{v3(-1, -1, -1), v3(0, 0, 0)}, 0.01, 1);
  const Interval ib = g->bounds(box);
  EXPECT_NEAR(ib.lo, std::sqrt(3.0), 1e-10);
  EXPECT_NEAR(ib.hi, std::sqrt(4 + 9 + 16.0), 1e-10);
  // sphere surface crossing the box: lower bound size.
  auto s = makeSphereFeature<3>(v3(0, 0, 0), 3, 0.01, 1);
  EXPECT_EQ(s->bounds(box).lo, 0.01);
  // convex features: the upper bound is attained at a corner (tight).
  auto t = makeTriangleFeature<3>({v3(0, 0, 0), v3(1, 0, 0), v3(0, 1, 0)}, 1e-6, 1);
  double at = 0;
  for (int m = 0; m < 8; ++m) at = std::max(at, t->value(corner(box, m)));
  EXPECT_NEAR(t->bounds(box).hi, at, 1e-10);
}

// ---------------------------------------------------------------------------------------------
// Lipschitz.

template <int D>
void checkLipschitz(uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (int rep = 0; rep < 3; ++rep) {
    for (auto& c : catalogue<D>(rng)) {
      int violations = 0;
      for (int k = 0; k < 300; ++k) {
        const AABB<D> box = randBox<D>(rng);
        const double L = c.field->lipschitz(box);
        ASSERT_GE(L, 0) << c.name;
        ASSERT_TRUE(std::isfinite(L)) << c.name;
        for (int i = 0; i < 30; ++i) {
          const Vec<D> x = randIn(rng, box), y = randIn(rng, box);
          if (std::abs(c.field->value(x) - c.field->value(y)) > L * distance(x, y) + 1e-12)
            ++violations;
        }
      }
      EXPECT_EQ(violations, 0) << c.name << " D=" << D;
    }
  }
}

TEST(Lipschitz, SoundForAllNodes3D) { checkLipschitz<3>(21); }
TEST(Lipschitz, SoundForAllNodes2D) { checkLipschitz<2>(22); }

template <int D>
void checkGradingTight(const std::string& name, const SpacingField<D>& f, double grading,
                       std::mt19937_64& rng) {
  const AABB<D> region{Vec<D>::filled(-1.5), Vec<D>::filled(2.5)};
  EXPECT_EQ(f.lipschitz(region), grading) << name;
  int checked = 0;
  double bestSlope = 0;
  for (int k = 0; k < 400; ++k) {
    const Vec<D> x = randIn(rng, region);
    const double v = f.value(x);
    const double h = 1e-6;
    double g2 = 0;
    bool flat = false;
    for (int i = 0; i < D; ++i) {
      Vec<D> xp = x, xm = x;
      xp[i] += h;
      xm[i] -= h;
      const double fp = f.value(xp), fm = f.value(xm);
      if (fp <= 1.5e-3 || fm <= 1.5e-3) flat = true;  // near or inside the feature
      g2 += std::pow((fp - fm) / (2 * h), 2);
    }
    if (flat || v < 0.05) continue;
    ++checked;
    EXPECT_NEAR(std::sqrt(g2), grading, 1e-4 * (1 + grading)) << name;
    const Vec<D> y = x + randVec<D>(rng, -1e-3, 1e-3);
    bestSlope = std::max(bestSlope, std::abs(f.value(x) - f.value(y)) / distance(x, y));
  }
  EXPECT_GT(checked, 100) << name;
  EXPECT_GE(bestSlope, 0.9 * grading) << name;
}

TEST(Lipschitz, FeatureGradientNormIsGrading) {
  std::mt19937_64 rng(23);
  const double g = 0.7, mu = 1e-3;
  checkGradingTight<3>("point", *makePointFeature<3>(v3(0.1, 0.2, 0.3), mu, g), g, rng);
  checkGradingTight<3>("segment", *makeSegmentFeature<3>(v3(0, 0, 0), v3(1, 0.5, 0.2), mu, g),
                       g, rng);
  checkGradingTight<3>("sphere", *makeSphereFeature<3>(v3(0.5, 0.5, 0.5), 0.4, mu, g), g, rng);
  checkGradingTight<3>("box", *makeBoxFeature<3>(AABB<3>{v3(0, 0, 0), v3(1, 0.5, 0.2)}, mu, g),
                       g, rng);
  checkGradingTight<3>(
      "triangle", *makeTriangleFeature<3>({v3(0, 0, 0), v3(1, 0, 0.2), v3(0.3, 1, 0.5)}, mu, g), g,
      rng);
  checkGradingTight<3>(
      "tetrahedron",
      *makeTetrahedronFeature({v3(0, 0, 0), v3(1, 0, 0), v3(0, 1, 0), v3(0.2, 0.3, 1)}, mu, g), g,
      rng);
  checkGradingTight<2>("triangle2", *makeTriangleFeature<2>({v2(0, 0), v2(1, 0.1), v2(0.3, 1)}, mu, g),
                       g, rng);
  checkGradingTight<2>("point2", *makePointFeature<2>(v2(0.1, 0.2), mu, g), g, rng);
  auto b = makeBoundaryFeature<3>(mu, g);
  b->bindBoundary(std::make_shared<PlaneDistance<3>>(v3(1, 2, 3), 0.3, 100.0));
  checkGradingTight<3>("boundary", *b, g, rng);
}

TEST(Lipschitz, ZeroWhereProvablyConstant) {
  auto f = makePointFeature<3>(v3(0, 0, 0), 1.0, 0.5);
  EXPECT_EQ(f->lipschitz(AABB<3>{v3(0, 0, 0), v3(1, 1, 0.5)}), 0);  // 0.5 * 1.5 <= 1
  EXPECT_EQ(f->lipschitz(AABB<3>{v3(0, 0, 0), v3(2, 2, 2)}), 0.5);
  EXPECT_EQ(makeConstantField<3>(3)->lipschitz(AABB<3>{v3(0, 0, 0), v3(1, 1, 1)}), 0);
}

TEST(Lipschitz, MinIgnoresChildrenAboveAnother) {
  std::vector<FieldPtr<3>> ch;
  ch.push_back(makeConstantField<3>(0.05));
  ch.push_back(makePointFeature<3>(v3(0, 0, 0), 0.001, 1));
  auto m = makeMinField<3>(std::move(ch));
  EXPECT_EQ(m->lipschitz(AABB<3>{v3(0.5, 0.5, 0.5), v3(1, 1, 1)}), 0);   // point >= 0.866
  EXPECT_EQ(m->lipschitz(AABB<3>{v3(-0.1, -0.1, -0.1), v3(0.1, 0.1, 0.1)}), 1);
}

TEST(BoundLipschitz, PaperExamples) {
  const AABB<3> unit{v3(0, 0, 0), v3(1, 1, 1)};
  {
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(0.05));
    ch.push_back(makePointFeature<3>(v3(0.2, 0.2, 0.1), 0.002, 0.3));
    auto m = makeMinField<3>(std::move(ch));
    const LipschitzBound r = boundLipschitz(*m, unit);
    EXPECT_DOUBLE_EQ(r.alpha, 0.3);
    EXPECT_GT(r.boxesExamined, 0);
    EXPECT_NE(r.method.find("adaptive cover"), std::string::npos);
  }
  {
    const double h = 0.05;  // the point is >= 0.2 * 1 away from every point of the region
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(h));
    ch.push_back(makePointFeature<3>(v3(-0.2, 0.5, 0.5), 0.001, 1));
    auto m = makeMinField<3>(std::move(ch));
    EXPECT_EQ(boundLipschitz(*m, unit).alpha, 0);
  }
  {
    auto s = makeScaleField<3>(2, makePointFeature<3>(v3(0.5, 0.5, 0.5), 0.01, 0.3));
    EXPECT_DOUBLE_EQ(boundLipschitz(*s, unit).alpha, 0.6);
  }
}

TEST(BoundLipschitz, SoundAndTightOnPlummerAndMixtures) {
  const AABB<3> unit{v3(0, 0, 0), v3(1, 1, 1)};
  auto p = makePlummerField<3>(v3(0.5, 0.5, 0.5), 1000, 0.2);
  const LipschitzBound r = boundLipschitz(*p, unit);
  const double exact = plummerSpacingDerivative(std::sqrt(0.75), 1000, 0.2);  // at a corner
  EXPECT_GE(r.alpha, exact);
  EXPECT_LE(r.alpha, exact * (1 + 1e-9));
  EXPECT_LT(r.boxesExamined, 1000);

  // Random mixtures: alpha bounds every observed slope.
  std::mt19937_64 rng(31);
  for (int rep = 0; rep < 5; ++rep) {
    for (auto& c : catalogue<3>(rng)) {
      const LipschitzBound b = boundLipschitz(*c.field, unit, 6);
      double slope = 0;
      for (int k = 0; k < 3000; ++k) {
        const Vec<3> x = randIn(rng, unit);
        const Vec<3> y = k % 2 ? randIn(rng, unit) : x + randVec<3>(rng, -0.01, 0.01);
        const double d = distance(x, y);
        if (d > 0) slope = std::max(slope, std::abs(c.field->value(x) - c.field->value(y)) / d);
      }
      EXPECT_LE(slope, b.alpha + 1e-9) << c.name;
      EXPECT_LE(b.boxesExamined, 200000) << c.name;
    }
  }
}

/// A test field whose local bound is the box's largest extent: refinement always lowers it, so
/// nothing is ever pruned and the whole tree is explored.
class ExtentField final : public SpacingField<3> {
 public:
  double value(const Vec<3>&) const override { return 1; }
  Interval bounds(const AABB<3>&) const override { return {1, 1}; }
  double lipschitz(const AABB<3>& box) const override { return box.maxExtent(); }
  double boundaryReach(const AABB<3>&, double) const override { return 0; }
  void bindBoundary(const std::shared_ptr<const BoundaryDistance<3>>&) override {}
  bool usesBoundary() const override { return false; }
  double boundaryResolution(double) const override { return kInf; }
  std::string describe() const override { return "extent"; }
};

TEST(BoundLipschitz, FullTreeAndBudget) {
  const ExtentField f;
  const AABB<3> unit{v3(0, 0, 0), v3(1, 1, 1)};
  const LipschitzBound full = boundLipschitz(f, unit, 3);
  EXPECT_EQ(full.boxesExamined, 1 + 8 + 64 + 512);
  EXPECT_DOUBLE_EQ(full.alpha, 0.125);  // the max over the 512 leaves
  EXPECT_EQ(full.method.find("budget"), std::string::npos);
  EXPECT_EQ(boundLipschitz(f, unit, 0).alpha, 1);
  // Depth 12 would need 8^12 boxes: the budget stops refinement, pending boxes count as leaves.
  const LipschitzBound capped = boundLipschitz(f, unit, 12);
  EXPECT_LE(capped.boxesExamined, 200000);
  EXPECT_GT(capped.boxesExamined, 100000);
  EXPECT_NE(capped.method.find("budget"), std::string::npos);
  EXPECT_GE(capped.alpha, 1.0 / 4096);  // still the max over a cover: a coarse box is pending
  EXPECT_LE(capped.alpha, 1);
}

// ---------------------------------------------------------------------------------------------
// Plummer.

TEST(Plummer, DerivativeMatchesFiniteDifferences) {
  for (double N : {1.0, 10.0, 1000.0, 1e6}) {
    for (double a : {0.1, 1.0, 3.0}) {
      for (double r = 0.01; r < 20; r *= 1.3) {
        const double h = 1e-5 * (r + a);
        const double fd = (plummerSpacing(r + h, N, a) - plummerSpacing(r - h, N, a)) / (2 * h);
        EXPECT_NEAR(plummerSpacingDerivative(r, N, a), fd, 1e-7 * (1 + std::abs(fd)))
            << "N=" << N << " a=" << a << " r=" << r;
      }
    }
  }
}

TEST(Plummer, ConstantAndPaperSlip) {
  const double k = (5.0 / 3.0) * std::cbrt(4 * M_PI / 3);
  EXPECT_NEAR(k, 2.68665, 1e-5);
  EXPECT_NEAR(plummerSpacingDerivative(1, 1, 1), k * std::pow(2.0, -1.0 / 6.0), 1e-14);
  // The paper prints 40 pi^(1/3) / 18 ~ 3.2549 for the same constant: a slip, by ~0.57.
  const double paper = 40 * std::cbrt(M_PI) / 18;
  EXPECT_GT(std::abs(paper - k), 0.5);
  EXPECT_NEAR(plummerSpacing(0, 8, 1), 0.5 * std::cbrt(4 * M_PI / 3), 1e-14);
}

TEST(Plummer, FieldValueBoundsAndDerivativeIncreasing) {
  const Vec<3> c = v3(0.2, -0.1, 0.4);
  auto f = makePlummerField<3>(c, 500, 0.7);
  std::mt19937_64 rng(41);
  for (int k = 0; k < 200; ++k) {
    const Vec<3> x = randVec<3>(rng, -3, 3);
    EXPECT_NEAR(f->value(x), plummerSpacing(distance(x, c), 500, 0.7), 1e-13);
  }
  double prev = -1;
  for (double r = 0; r < 100; r += 0.05) {
    const double d = plummerSpacingDerivative(r, 500, 0.7);
    EXPECT_GT(d, prev);
    prev = d;
  }
  const AABB<3> box{v3(1, 1, 1), v3(2, 2, 2)};
  EXPECT_NEAR(f->lipschitz(box), plummerSpacingDerivative(box.farthestDistanceTo(c), 500, 0.7),
              1e-9);
}

// ---------------------------------------------------------------------------------------------
// Boundary terms.

TEST(Boundary, ThrowsBeforeBindAndUsesDistance) {
  auto b = makeBoundaryFeature<3>(0.01, 0.5);
  EXPECT_THROW(b->value(v3(0, 0, 0)), std::logic_error);
  EXPECT_TRUE(b->usesBoundary());
  EXPECT_EQ(b->boundaryResolution(1), 0.02);  // size / grading
  b->bindBoundary(std::make_shared<PlaneDistance<3>>(v3(0, 0, 1), 0, 0.2));
  EXPECT_DOUBLE_EQ(b->value(v3(5, 5, 0.1)), 0.05);
  EXPECT_DOUBLE_EQ(b->value(v3(5, 5, 0.001)), 0.01);
  EXPECT_DOUBLE_EQ(b->value(v3(5, 5, 7)), 0.1);  // clamped at reach 0.2
  EXPECT_FALSE(makeConstantField<3>(1)->usesBoundary());
  EXPECT_EQ(makePointFeature<3>(v3(0, 0, 0), 1, 1)->boundaryResolution(1), kInf);
}

TEST(Boundary, BindForwardsThroughMinAndScale) {
  std::vector<FieldPtr<3>> ch;
  ch.push_back(makeConstantField<3>(0.05));
  ch.push_back(makeBoundaryFeature<3>(0.01, 1));
  auto s = makeScaleField<3>(0.5, makeMinField<3>(std::move(ch)));
  EXPECT_TRUE(s->usesBoundary());
  EXPECT_DOUBLE_EQ(s->boundaryResolution(1), 0.01);  // size 0.005 / grading 0.5
  EXPECT_THROW(s->value(v3(0, 0, 0)), std::logic_error);
  s->bindBoundary(std::make_shared<PlaneDistance<3>>(v3(1, 0, 0), 0, 1.0));
  EXPECT_DOUBLE_EQ(s->value(v3(0.02, 0, 0)), 0.01);
}

TEST(Boundary, Reach) {
  const AABB<3> box{v3(0, 0, 0), v3(1, 1, 1)};
  auto mk = [](double grading) {
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(0.05));
    ch.push_back(makeBoundaryFeature<3>(0.01, grading));
    return makeMinField<3>(std::move(ch));
  };
  EXPECT_DOUBLE_EQ(mk(1)->boundaryReach(box, kInf), 0.05);
  EXPECT_DOUBLE_EQ(makeScaleField<3>(0.5, mk(1))->boundaryReach(box, kInf), 0.05);
  EXPECT_DOUBLE_EQ(makeScaleField<3>(0.5, mk(0.5))->boundaryReach(box, kInf), 0.1);
  EXPECT_DOUBLE_EQ(mk(0.5)->boundaryReach(box, kInf), 0.1);
  // scale with a finite cap from above: 2 * child <= 0.04  <=>  child <= 0.02.
  EXPECT_DOUBLE_EQ(makeScaleField<3>(2, mk(1))->boundaryReach(box, 0.04), 0.02);
  EXPECT_EQ(makeBoundaryFeature<3>(0.01, 1)->boundaryReach(box, kInf), kInf);
  EXPECT_EQ(makeBoundaryFeature<3>(0.01, 1)->boundaryReach(box, 0.005), 0);
  EXPECT_EQ(makeConstantField<3>(1)->boundaryReach(box, kInf), 0);
  {  // the cap is below the boundary's size: the boundary never decides
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(0.005));
    ch.push_back(makeBoundaryFeature<3>(0.01, 1));
    EXPECT_EQ(makeMinField<3>(std::move(ch))->boundaryReach(box, kInf), 0);
  }
  {  // the cap comes from another child's upper bound over the box: point hi = 0.1*sqrt(3)
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makePointFeature<3>(v3(0, 0, 0), 0.001, 0.1));
    ch.push_back(makeBoundaryFeature<3>(0.01, 2));
    EXPECT_NEAR(makeMinField<3>(std::move(ch))->boundaryReach(box, kInf), 0.05 * std::sqrt(3.0),
                1e-9);
  }
  {  // two boundary terms: each is capped by the other's upper bound (infinite: unbound)
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(0.2));
    ch.push_back(makeBoundaryFeature<3>(0.01, 1));
    ch.push_back(makeBoundaryFeature<3>(0.01, 4));
    EXPECT_DOUBLE_EQ(makeMinField<3>(std::move(ch))->boundaryReach(box, kInf), 0.2);
  }
}

// ---------------------------------------------------------------------------------------------
// The feature_size node, on estimates of the local feature size of real domains.

std::shared_ptr<const FeatureSizeLattice> featureSizeOf(const CsgNode<3>& root, double voxel, double reach) {
  FeatureSizeOptions o;
  o.voxelSize = voxel;
  o.reach = reach;
  return estimateFeatureSize(CsgDomain<3>(root), o);
}

CsgNode<3> slabBox(double t) { return test::makeBox<3>(v3(0, 0, 0), v3(1, 1, t)); }

/// The block with a spherical hole of examples/block-with-hole.json.
CsgNode<3> blockWithHole() {
  return test::makeOp<3>(CsgOp::Difference, {test::makeBox<3>(v3(0, 0, 0), v3(1, 1, 0.4)),
                                             test::makeSphere<3>(v3(0.5, 0.5, 0.4), 0.25)});
}

FieldPtr<3> boundFeatureSize(double size, double fraction, double grading,
                             const std::shared_ptr<const FeatureSizeLattice>& lfs) {
  FieldPtr<3> f = makeFeatureSizeField(size, fraction, grading);
  f->bindFeatureSize(lfs);
  return f;
}

TEST(FeatureSizeNode, SlabValueIsTheFractionOfHalfTheThickness) {
  // Away from the side faces (whose convex creases bring lfs down) the slab's lfs is t/2, and a
  // grading of at least 0.2 lets the envelope rise from the sides to fraction * t/2 within 0.15.
  const double t = 0.05, voxel = t / 10;
  const auto lfs = featureSizeOf(slabBox(t), voxel, 0.2);
  std::mt19937_64 rng(41);
  for (const auto& [fraction, grading] : std::vector<std::pair<double, double>>{{0.5, 1}, {0.5, 0.2}, {1, 2}}) {
    const auto f = boundFeatureSize(0.001, fraction, grading, lfs);
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vec<3> x = randIn(rng, AABB<3>{v3(0.15, 0.15, 0), v3(0.85, 0.85, t)});
      worst = std::max(worst, std::abs(f->value(x) - fraction * t / 2));
    }
    EXPECT_LT(worst, fraction * 0.5 * voxel) << fraction << " " << grading;
  }
  // Where fraction * t/2 is below the size, the size.
  EXPECT_DOUBLE_EQ(boundFeatureSize(0.02, 0.5, 1, lfs)->value(v3(0.5, 0.5, t / 2)), 0.02);
}

TEST(FeatureSizeNode, BoundsAndLipschitzAreSound) {
  // Random boxes from tiny to larger than the lattice, partly outside it and the domain.
  const auto lfs = featureSizeOf(blockWithHole(), 0.04, 0.3);
  std::vector<std::pair<std::string, FieldPtr<3>>> fields;
  fields.emplace_back("graded", boundFeatureSize(0.005, 0.5, 0.2, lfs));
  fields.emplace_back("steep", boundFeatureSize(0.02, 1, 3, lfs));
  fields.emplace_back("gentle", boundFeatureSize(0.001, 0.3, 0.05, lfs));
  {
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(0.03));
    ch.push_back(makeFeatureSizeField(0.002, 0.5, 0.3));
    auto m = makeMinField<3>(std::move(ch));
    m->bindFeatureSize(lfs);
    fields.emplace_back("min", std::move(m));
  }
  std::mt19937_64 rng(42);
  for (const auto& [name, f] : fields) {
    int badBounds = 0, badSlopes = 0;
    for (int k = 0; k < 600; ++k) {
      AABB<3> box = randBox<3>(rng);
      box.lo = 0.6 * box.lo + v3(0.1, 0.1, -0.2);
      box.hi = 0.6 * box.hi + v3(0.1, 0.1, -0.2);
      const Interval iv = f->bounds(box);
      const double L = f->lipschitz(box);
      ASSERT_TRUE(std::isfinite(iv.hi) && std::isfinite(L)) << name;
      for (int i = 0; i < 40; ++i) {
        const Vec<3> x = i < 8 ? corner(box, i) : randIn(rng, box), y = randIn(rng, box);
        const double fx = f->value(x), fy = f->value(y);
        if (!(iv.lo <= fx && fx <= iv.hi)) ++badBounds;
        if (std::abs(fx - fy) > L * distance(x, y) + 1e-12) ++badSlopes;
      }
    }
    EXPECT_EQ(badBounds, 0) << name;
    EXPECT_EQ(badSlopes, 0) << name;
  }
}

TEST(FeatureSizeNode, BoundsHoldBeyondTheLattice) {
  // A wide band (reach 1) over a thin slab: the lattice ends 3 voxels beyond the domain's box with
  // values near fraction * t/2, far below the background min(fraction, grading) * reach = 0.5
  // that every point beyond it reads. Boxes across that edge and beyond it must see both.
  const auto f = boundFeatureSize(0.001, 0.5, 1, featureSizeOf(slabBox(0.05), 0.01, 1.0));
  const Vec<3> far = v3(5.5, 5.5, 5.5);
  EXPECT_FLOAT_EQ(f->value(far), 0.5);
  for (const AABB<3>& box : {AABB<3>{v3(5, 5, 5), v3(6, 6, 6)}, AABB<3>{v3(0.2, 0.2, 0), v3(0.8, 0.8, 0.5)},
                             AABB<3>{v3(-2, -2, -2), v3(3, 3, 3)}, AABB<3>{v3(0.5, 0.5, 0.06), v3(0.51, 0.51, 0.2)},
                             AABB<3>{v3(-1e12, -1e12, -1e12), v3(1e12, 1e12, 1e12)}}) {  // beyond int coordinates
    const Interval iv = f->bounds(box);
    for (const Vec<3>& x : {box.lo, box.hi, box.center()}) {
      EXPECT_LE(iv.lo, f->value(x));
      EXPECT_GE(iv.hi, f->value(x));
    }
  }
}

TEST(FeatureSizeNode, LipschitzOverTheDomainIsAtMostRootThreeGrading) {
  // Neighbouring lattice values of the envelope differ by at most grading * h, so the
  // interpolant is at most sqrt(3) grading steep, however steep the estimate (up to 2 at sheets'
  // ends and creases).
  const auto lfs = featureSizeOf(blockWithHole(), 0.02, 0.5);
  const AABB<3> region{v3(0, 0, 0), v3(1, 1, 0.4)};
  for (double grading : {0.05, 0.2, 0.3}) {
    const LipschitzBound b = boundLipschitz(*boundFeatureSize(0.001, 0.5, grading, lfs), region);
    std::printf("feature_size grading %g: alpha over the block with a hole %.4f\n", grading, b.alpha);
    EXPECT_LE(b.alpha, std::sqrt(3.0) * grading * (1 + 1e-6));
    EXPECT_GE(b.alpha, grading);
  }
}

TEST(FeatureSizeNode, ReachBindingAndForwarding) {
  const AABB<3> box{v3(0, 0, 0), v3(1, 1, 1)};
  auto withCap = [](double cap, double size, double fraction, double grading) {
    std::vector<FieldPtr<3>> ch;
    ch.push_back(makeConstantField<3>(cap));
    ch.push_back(makeFeatureSizeField(size, fraction, grading));
    return makeMinField<3>(std::move(ch));
  };
  EXPECT_EQ(makeFeatureSizeField(0.01, 0.5, 0.2)->boundaryReach(box, kInf), kInf);
  EXPECT_DOUBLE_EQ(withCap(0.05, 0.01, 0.5, 0.2)->boundaryReach(box, kInf), 0.25);  // cap / grading
  EXPECT_DOUBLE_EQ(withCap(0.05, 0.01, 0.5, 1)->boundaryReach(box, kInf), 0.1);     // cap / fraction
  EXPECT_DOUBLE_EQ(makeScaleField<3>(2, withCap(0.05, 0.01, 0.5, 1))->boundaryReach(box, 0.04), 0.04);
  EXPECT_EQ(withCap(0.005, 0.01, 0.5, 1)->boundaryReach(box, kInf), 0);  // the size is above the cap
  EXPECT_EQ(withCap(0.05, 0.01, 0.5, 0)->boundaryReach(box, kInf), 0);   // grading 0: the size

  auto f = makeScaleField<3>(3, withCap(0.05, 0.01, 0.5, 0.2));
  EXPECT_TRUE(f->usesFeatureSize());
  EXPECT_FALSE(f->usesBoundary());
  EXPECT_FALSE(makeBoundaryFeature<3>(0.01, 1)->usesFeatureSize());
  EXPECT_DOUBLE_EQ(f->featureSizeFloor(), 0.02);  // size / fraction, whatever the scale
  EXPECT_EQ(makeConstantField<3>(1)->featureSizeFloor(), kInf);
  EXPECT_THROW(f->value(v3(0.5, 0.5, 0.5)), std::logic_error);
  const auto unbound = makeFeatureSizeField(0.01, 0.5, 0.2);
  EXPECT_EQ(unbound->bounds(box).lo, 0.01);
  EXPECT_EQ(unbound->bounds(box).hi, kInf);
  EXPECT_EQ(unbound->lipschitz(box), kInf);

  const auto lfs = featureSizeOf(slabBox(0.05), 0.01, 0.1);
  f->bindFeatureSize(lfs);
  EXPECT_NEAR(f->value(v3(0.5, 0.5, 0.025)), 3 * 0.0125, 3 * 0.005);
  // Beyond the band (reach 0.1) the envelope is min(fraction, grading) * reach, continuously.
  EXPECT_FLOAT_EQ(boundFeatureSize(0.001, 0.5, 0.2, lfs)->value(v3(10, -3, 7)), 0.2 * 0.1);
  EXPECT_FLOAT_EQ(boundFeatureSize(0.001, 0.5, 1, lfs)->value(v3(10, -3, 7)), 0.5 * 0.1);
  // Grading 0: the envelope is the smallest estimate, clamped to 0: the size everywhere.
  const auto flat = boundFeatureSize(0.01, 0.5, 0, lfs);
  EXPECT_EQ(flat->value(v3(0.5, 0.5, 0.025)), 0.01);
  EXPECT_EQ(flat->lipschitz(AABB<3>{v3(0, 0, 0), v3(1, 1, 0.05)}), 0);
  EXPECT_EQ(makeFeatureSizeField(0.002, 0.5, 0.25)->describe(), "feature_size(size 0.002, fraction 0.5, grading 0.25)");
}

// ---------------------------------------------------------------------------------------------
// describe() and validation.

TEST(Describe, ExactText) {
  std::vector<FieldPtr<3>> ch;
  ch.push_back(makeConstantField<3>(0.05));
  ch.push_back(makeBoundaryFeature<3>(0.01, 1));
  ch.push_back(makePointFeature<3>(v3(0.2, 0.2, 0.1), 0.002, 0.3));
  EXPECT_EQ(makeMinField<3>(std::move(ch))->describe(),
            "min(constant 0.05, boundary(size 0.01, grading 1), "
            "point(at [0.2, 0.2, 0.1], size 0.002, grading 0.3))");
  EXPECT_EQ(makeScaleField<2>(2, makePlummerField<2>(v2(0, 1), 1000, 1))->describe(),
            "scale(by 2, plummer(center [0, 1], stars 1000, scale 1))");
  EXPECT_EQ(makeSegmentFeature<2>(v2(0, 0), v2(1, 0.5), 0.1, 2)->describe(),
            "segment(from [0, 0], to [1, 0.5], size 0.1, grading 2)");
  EXPECT_EQ(makeTriangleFeature<2>({v2(0, 0), v2(1, 0), v2(0, 1)}, 0.1, 1)->describe(),
            "triangle(vertices [[0, 0], [1, 0], [0, 1]], size 0.1, grading 1)");
}

TEST(Validation, FactoriesReject) {
  try {
    makePointFeature<3>(v3(0, 0, 0), -1, 1);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("size must be positive"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got -1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(makePointFeature<3>(v3(0, 0, 0), 0.1, -1), std::invalid_argument);
  EXPECT_THROW(makePointFeature<3>(v3(0, 0, 0), kInf, 1), std::invalid_argument);
  EXPECT_THROW(makePointFeature<3>(v3(0, 0, 0), 0.1, std::nan("")), std::invalid_argument);
  EXPECT_THROW(makePointFeature<3>(v3(0, kInf, 0), 0.1, 1), std::invalid_argument);
  EXPECT_THROW(makeConstantField<2>(0), std::invalid_argument);
  EXPECT_THROW(makeSphereFeature<3>(v3(0, 0, 0), 0, 0.1, 1), std::invalid_argument);
  EXPECT_THROW(makeBoundaryFeature<3>(0, 1), std::invalid_argument);
  EXPECT_THROW(makePlummerField<3>(v3(0, 0, 0), 0, 1), std::invalid_argument);
  EXPECT_THROW(makePlummerField<3>(v3(0, 0, 0), 10, -1), std::invalid_argument);
  EXPECT_THROW(makeMinField<3>({}), std::invalid_argument);
  EXPECT_THROW(makeScaleField<3>(0, makeConstantField<3>(1)), std::invalid_argument);
  EXPECT_THROW(makeBoxFeature<3>(AABB<3>{v3(1, 0, 0), v3(0, 1, 1)}, 0.1, 1),
               std::invalid_argument);
  EXPECT_NO_THROW(makePointFeature<3>(v3(0, 0, 0), 0.1, 0));
  EXPECT_THROW(makeFeatureSizeField(0, 0.5, 1), std::invalid_argument);
  EXPECT_THROW(makeFeatureSizeField(0.01, 0, 1), std::invalid_argument);
  EXPECT_THROW(makeFeatureSizeField(0.01, 1.5, 1), std::invalid_argument);
  EXPECT_THROW(makeFeatureSizeField(0.01, 0.5, -1), std::invalid_argument);
  EXPECT_THROW(makeFeatureSizeField(0.01, 0.5, kInf), std::invalid_argument);
  EXPECT_NO_THROW(makeFeatureSizeField(0.01, 1, 0));
  EXPECT_THROW(boundLipschitz(*makeConstantField<3>(1), AABB<3>{}), std::invalid_argument);
}

}  // namespace
}  // namespace wellspaced
