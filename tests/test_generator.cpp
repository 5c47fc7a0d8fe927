// The paper's guarantees as properties on many random scenes (Lemma 5: a g-spaced
// (2 + alpha_g)-sample), checked independently of the generator's own conflict search.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <map>
#include <random>
#include <set>

#include "checks.h"
#include "csg_builders.h"
#include "wellspaced/generator/generate_points.h"
#include "wellspaced/generator/huge_pages.h"
#include "wellspaced/generator/octree.h"
#include "wellspaced/generator/point_limit.h"
#include "wellspaced/generator/sample_sharp_features.h"
#include "../generator/src/candidate_buckets.h"
#include "../generator/src/candidate_lattice.h"
#include "../generator/src/code_index.h"
#include "../generator/src/seed_index.h"
#include "../generator/src/sort_distinct_keys.h"

namespace wellspaced {
namespace {

using test::uniformIn;

template <int D>
AABB<D> unitBox() {
  return {Vec<D>::filled(0), Vec<D>::filled(1)};
}

template <int D>
CsgNode<D> boxNode(const AABB<D>& b) {
  return test::makeBox<D>(b.lo, b.hi);
}
using test::makeOp;
using test::makeSphere;

/// A random CSG of boxes and spheres around the unit box, never empty.
template <int D>
CsgNode<D> randomDomain(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  AABB<D> box;
  for (int i = 0; i < D; ++i) {
    box.lo[i] = 0.1 * u(rng);
    box.hi[i] = 0.7 + 0.3 * u(rng);
  }
  const Vec<D> c = uniformIn(box, rng);
  const double r = 0.15 + 0.25 * u(rng);
  switch (rng() % 5) {
    case 0: return boxNode(box);
    case 1: return makeOp<D>(CsgOp::Difference, {boxNode(box), makeSphere<D>(c, r)});
    case 2: return makeOp<D>(CsgOp::Union, {boxNode(box), makeSphere<D>(box.hi, r)});
    case 3: return makeOp<D>(CsgOp::Intersection, {boxNode(box), makeSphere<D>(box.center(), 0.55)});
    default: return makeOp<D>(CsgOp::Union, {makeSphere<D>(c, r), makeSphere<D>(box.center(), 0.3)});
  }
}

/// A random formula: a constant cap with point, segment and sphere features under min.
template <int D>
FieldPtr<D> randomSpacing(std::mt19937_64& rng, double cap) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<FieldPtr<D>> terms;
  terms.push_back(makeConstantField<D>(cap));
  const AABB<D> unit = unitBox<D>();
  terms.push_back(makePointFeature<D>(uniformIn(unit, rng), cap * (0.2 + 0.3 * u(rng)), 0.2 + 0.8 * u(rng)));
  if (rng() % 2)
    terms.push_back(makeSegmentFeature<D>(uniformIn(unit, rng), uniformIn(unit, rng), cap * (0.3 + 0.3 * u(rng)),
                                          0.3 + 0.7 * u(rng)));
  if (rng() % 2)
    terms.push_back(makeSphereFeature<D>(uniformIn(unit, rng), 0.2 + 0.2 * u(rng), cap * (0.3 + 0.3 * u(rng)), 0.5));
  FieldPtr<D> f = makeMinField<D>(std::move(terms));
  if (rng() % 3 == 0) f = makeScaleField<D>(0.8 + 0.4 * u(rng), std::move(f));
  return f;
}

template <int D>
struct Run {
  std::unique_ptr<CsgDomain<D>> domain;
  FieldPtr<D> field;
  double alpha = 0, scale = 1;
  PointGenerationResult<D> result;
};

/// The generation of the field over the domain, with the scale of beta = 0.4.
template <int D>
Run<D> runOn(CsgNode<D> domain, FieldPtr<D> field, const PointGenerationOptions& o) {
  Run<D> run;
  run.domain = std::make_unique<CsgDomain<D>>(std::move(domain));
  run.field = std::move(field);
  run.alpha = boundLipschitz(*run.field, run.domain->bounds()).alpha;
  const double beta = 0.4;
  run.scale = run.alpha >= beta ? beta / run.alpha : 1;
  run.result = generateWellSpacedPoints(*run.domain, *run.field, run.scale, o);
  return run;
}

template <int D>
Run<D> runScene(std::uint64_t sceneSeed, double cap, int threads = 0, std::uint64_t seed = 7) {
  std::mt19937_64 rng(sceneSeed);
  CsgNode<D> domain = randomDomain<D>(rng);
  FieldPtr<D> field = randomSpacing<D>(rng, cap);
  PointGenerationOptions o;
  o.seed = seed;
  o.threads = threads;
  return runOn<D>(std::move(domain), std::move(field), o);
}

template <int D>
void checkGuarantees(const Run<D>& run, std::mt19937_64& probeRng) {
  const auto& pts = run.result.points;
  ASSERT_GT(pts.size(), 10u);
  ASSERT_EQ(pts.size(), run.result.spacing.size());
  EXPECT_EQ(run.result.stats.unresolvedLeaves, 0u);
  // Every seed inside the domain, with the spacing of the conflict test.
  std::vector<double> g(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    ASSERT_TRUE(run.domain->contains(pts[i])) << "seed " << i << " outside the domain";
    g[i] = run.scale * run.field->value(pts[i]);
    ASSERT_DOUBLE_EQ(g[i], run.result.spacing[i]);
  }
  // Spacing: no pair closer than min(g(p), g(q)).
  EXPECT_GE(test::bruteForceSpacingRatio(pts, g), 1.0);
  // Coverage (Lemma 5) in the interior: probes farther than g(x) from the boundary.
  const double delta = 2 + run.scale * run.alpha;
  const AABB<D> box = run.domain->bounds();
  int probes = 0;
  double worst = 0;
  for (int k = 0; k < 20000 && probes < 600; ++k) {
    const Vec<D> x = uniformIn(box, probeRng);
    const double gx = run.scale * run.field->value(x);
    if (run.domain->signedBound(x) > -gx) continue;
    ++probes;
    worst = std::max(worst, test::nearestDistance(pts, x) / gx);
  }
  EXPECT_GT(probes, 50);
  EXPECT_LE(worst, delta) << "coverage ratio " << worst << " exceeds 2 + alpha_g = " << delta;
}

TEST(Generator, SpacingCoverageAndMembershipOnRandomScenes3D) {
  std::mt19937_64 probeRng(11);
  for (std::uint64_t s = 1; s <= 16; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    checkGuarantees(runScene<3>(s, 0.09), probeRng);
  }
}

TEST(Generator, SpacingCoverageAndMembershipOnRandomScenes2D) {
  std::mt19937_64 probeRng(12);
  for (std::uint64_t s = 1; s <= 16; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    checkGuarantees(runScene<2>(100 + s, 0.03), probeRng);
  }
}

// Coarse spacing: the filter's tiles are then hardly larger than g, so a tile's halo reaches
// beyond the near third of its neighbours (the slabs their seeds are ordered by).
TEST(Generator, SpacingCoverageAndMembershipOnCoarseRandomScenes3D) {
  std::mt19937_64 probeRng(13);
  for (std::uint64_t s = 1; s <= 8; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    checkGuarantees(runScene<3>(200 + s, 0.25), probeRng);
  }
}

TEST(Generator, SpacingCoverageAndMembershipOnCoarseRandomScenes2D) {
  std::mt19937_64 probeRng(14);
  for (std::uint64_t s = 1; s <= 8; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    checkGuarantees(runScene<2>(300 + s, 0.1), probeRng);
  }
}

TEST(Generator, LargeUniformSetIsSpacedByGridCheck) {
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  auto field = makeConstantField<3>(0.025);
  PointGenerationOptions o;
  o.seed = 3;
  const auto r = generateWellSpacedPoints(cube, *field, 1.0, o);
  ASSERT_GT(r.points.size(), 30000u);
  EXPECT_GE(test::gridSpacingRatio(r.points, r.spacing, 0.025), 1.0);
  // A maximal set at constant spacing h holds well over the lattice-free lower bound of points.
  EXPECT_GT(double(r.points.size()), 0.4 / std::pow(0.025, 3));
}

TEST(Generator, SameSeedSamePointsForAnyThreadCount) {
  const auto one = runScene<3>(5, 0.07, 1, 42);
  const auto two = runScene<3>(5, 0.07, 2, 42);
  ASSERT_EQ(one.result.points.size(), two.result.points.size());
  for (std::size_t i = 0; i < one.result.points.size(); ++i) ASSERT_EQ(one.result.points[i], two.result.points[i]);
  const auto other = runScene<3>(5, 0.07, 2, 43);
  EXPECT_FALSE(other.result.points.size() == one.result.points.size() &&
               other.result.points.front() == one.result.points.front());
  const auto one2d = runScene<2>(5, 0.02, 1, 42);
  const auto two2d = runScene<2>(5, 0.02, 2, 42);
  ASSERT_EQ(one2d.result.points.size(), two2d.result.points.size());
  for (std::size_t i = 0; i < one2d.result.points.size(); ++i)
    ASSERT_EQ(one2d.result.points[i], two2d.result.points[i]);
}

/// Fixed seeds of spacing h on a square lattice of pitch 1.5 h across the unit cube, in the plane
/// where coordinate `normal` is `at`.
FixedSeeds<3> latticePlane(double h, int normal, double at) {
  FixedSeeds<3> fixed;
  for (int i = 0; i * 1.5 * h <= 1; ++i)
    for (int j = 0; j * 1.5 * h <= 1; ++j) {
      Vec<3> p;
      p[normal] = at;
      p[(normal + 1) % 3] = i * 1.5 * h;
      p[(normal + 2) % 3] = j * 1.5 * h;
      fixed.points.push_back(p);
      fixed.spacing.push_back(h);
    }
  return fixed;
}

TEST(Generator, FixedSeedsLeadAndRepelCandidates) {
  // A plane of fixed seeds across the cube, as the boundary pass places lower-dimensional seeds
  // before the interior.
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  const double h = 0.05;
  auto field = makeConstantField<3>(h);
  const FixedSeeds<3> fixed = latticePlane(h, 2, 0.5);
  PointGenerationOptions o;
  o.seed = 9;
  const auto r = generateWellSpacedPoints(cube, *field, 1.0, o, fixed);
  ASSERT_GT(r.points.size(), fixed.points.size() + 1000);
  EXPECT_EQ(r.stats.fixedPoints, fixed.points.size());
  for (std::size_t i = 0; i < fixed.points.size(); ++i) ASSERT_EQ(r.points[i], fixed.points[i]);
  EXPECT_GE(test::bruteForceSpacingRatio(r.points, r.spacing), 1.0);
  std::mt19937_64 rng(4);
  double worst = 0;
  for (int k = 0; k < 500; ++k) {
    const Vec<3> x = uniformIn(AABB<3>{Vec<3>::filled(h), Vec<3>::filled(1 - h)}, rng);
    worst = std::max(worst, test::nearestDistance(r.points, x) / h);
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_THROW(generateWellSpacedPoints(cube, *field, 1.0, o, FixedSeeds<3>{{Vec<3>{}}, {}}), std::invalid_argument);
}

TEST(BoundaryPass, CornersAndCreasesAreSampledOnTheirCurves) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(0, 1);
  for (int scene = 0; scene < 8; ++scene) {
    SCOPED_TRACE("scene " + std::to_string(scene));
    const Vec<3> c{{u(rng), u(rng), 0.5 + 0.5 * u(rng)}};
    const CsgOp op = scene % 2 ? CsgOp::Difference : CsgOp::Union;
    const CsgDomain<3> domain(makeOp<3>(op, {boxNode(AABB<3>{Vec<3>::filled(0), Vec<3>{{1, 1, 0.6}}}),
                                             makeSphere<3>(c, 0.2 + 0.2 * u(rng))}));
    const FieldPtr<3> field = randomSpacing<3>(rng, 0.08);
    const double alpha = boundLipschitz(*field, domain.bounds()).alpha;
    const double scale = alpha >= 0.4 ? 0.4 / alpha : 1;
    const SharpFeatures features = findSharpFeatures(domain);
    const FeatureSeeds fs = sampleSharpFeatures(features, *field, scale, 5);
    const auto& pts = fs.seeds.points;
    // Every corner is a seed, first.
    ASSERT_GE(features.corners.size(), 8u);
    // The box edges alone (length 10.4) need more than 10.4 / (3 max g) seeds to be covered.
    ASSERT_GE(pts.size(), features.corners.size() + std::size_t(10.4 / (3 * 0.08)));
    for (std::size_t i = 0; i < features.corners.size(); ++i) {
      EXPECT_EQ(pts[i], features.corners[i]);
      EXPECT_EQ(fs.dimension[i], 0);
    }
    // Crease seeds on both of their surfaces, to 1e-9 relative, and on the boundary.
    for (std::size_t i = features.corners.size(); i < pts.size(); ++i) {
      EXPECT_EQ(fs.dimension[i], 1);
      for (const SurfaceId& sid : fs.surfaces[i]) {
        const CsgNode<3>& p = *domain.primitives()[sid.primitive];
        const double off = p.op == CsgOp::Sphere
                               ? std::abs(distance(pts[i], p.center) - p.radius)
                               : std::abs(pts[i][sid.face / 2] - (sid.face % 2 ? p.box.hi[sid.face / 2] : p.box.lo[sid.face / 2]));
        EXPECT_LE(off, 1e-9);
      }
      EXPECT_LE(std::abs(domain.signedBound(pts[i])), 1e-9);
      EXPECT_DOUBLE_EQ(fs.seeds.spacing[i], scale * field->value(pts[i]));
    }
    // Spacing wherever a crease seed is involved (corners are kept even when closer).
    for (std::size_t i = features.corners.size(); i < pts.size(); ++i)
      for (std::size_t j = 0; j < pts.size(); ++j)
        if (j != i) {
          ASSERT_GE(distance(pts[i], pts[j]), std::min(fs.seeds.spacing[i], fs.seeds.spacing[j]));
        }
    // Coverage along the creases: Lemma 5 in one dimension.
    const double delta = 2 + scale * alpha;
    for (const CreaseCurve& crease : features.creases)
      for (int k = 0; k <= 20; ++k) {
        const Vec<3> x = crease.pointAtLength(crease.length() * k / 20.0);
        EXPECT_LE(test::nearestDistance(pts, x), delta * scale * field->value(x));
      }
  }
}

template <int D>
void checkOctree(std::uint64_t sceneSeed, double cap, int L) {
  std::mt19937_64 rng(sceneSeed);
  CsgDomain<D> domain(randomDomain<D>(rng));
  FieldPtr<D> field = randomSpacing<D>(rng, cap);
  OctreeOptions o;
  o.oversampling = L;
  BalancedOctree<D> tree(domain, [&](const AABB<D>& b) { return field->bounds(b).lo; }, o);
  const auto& leaves = tree.leaves();
  ASSERT_GT(leaves.size(), 20u);
  ASSERT_LT(leaves.size(), 6000u);
  EXPECT_EQ(tree.unresolvedLeaves(), 0u);
  const double alpha = boundLipschitz(*field, domain.bounds()).alpha;
  std::vector<AABB<D>> boxes;
  for (const auto& leaf : leaves) boxes.push_back(tree.leafBox(leaf));
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    ASSERT_TRUE(i == 0 || leaves[i - 1].code < leaves[i].code) << "leaves not in Morton order";
    const AABB<D>& b = boxes[i];
    EXPECT_NE(domain.classify(b), BoxClass::Outside);
    const double s = b.hi[0] - b.lo[0];
    // Leaf-size bounds: every cell's diameter is below g anywhere in the leaf (the 1-sample)...
    double gMin = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 16; ++k) gMin = std::min(gMin, field->value(uniformIn(b, rng)));
    EXPECT_GE(gMin, std::sqrt(double(D)) * s / L * (1 - 1e-12));
    // ...and leaves are not needlessly small: a leaf was split from a parent too large for g, or
    // to balance a neighbour; by Lipschitz continuity (Bern-Eppstein-Gilbert) both keep g/s bounded.
    const double bound = 4 * std::sqrt(double(D)) * (2.0 / L + 2 * alpha) * 2;
    EXPECT_LE(gMin / s, bound);
    if (leaves[i].inside) {
      EXPECT_EQ(domain.classify(b), BoxClass::Inside);
    }
  }
  // 2:1 balance, brute force over all pairs of leaves that touch (face, edge or corner).
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      bool touch = true;
      for (int k = 0; k < D; ++k)
        touch = touch && boxes[i].lo[k] <= boxes[j].hi[k] + 1e-12 && boxes[j].lo[k] <= boxes[i].hi[k] + 1e-12;
      if (touch) {
        ASSERT_LE(std::abs(int(leaves[i].level) - int(leaves[j].level)), 1) << "leaves " << i << ", " << j;
      }
    }
  // findLeaf agrees with the boxes.
  for (int k = 0; k < 200; ++k) {
    const long i = long(rng() % leaves.size());
    const long found = tree.findLeaf(uniformIn(boxes[i], rng));
    EXPECT_EQ(found, i);
  }
}

TEST(Octree, BalancedLeafSizesTrackSpacing3D) {
  for (std::uint64_t s = 1; s <= 6; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    checkOctree<3>(200 + s, 0.2, 2);
  }
  checkOctree<3>(300, 0.3, 3);
}

TEST(Octree, BalancedLeafSizesTrackSpacing2D) {
  for (std::uint64_t s = 1; s <= 6; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    checkOctree<2>(400 + s, 0.05, 2);
  }
}

TEST(Octree, ConstantSpacingGivesUniformLeaves) {
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  OctreeOptions o;
  BalancedOctree<3> tree(cube, [](const AABB<3>&) { return 0.1; }, o);
  // Split while sqrt(3) s / 2 > 0.1: s = 1/16 is the first side below 0.1155.
  EXPECT_EQ(tree.leaves().size(), 4096u);
  for (const auto& leaf : tree.leaves()) EXPECT_EQ(leaf.level, 4);
  EXPECT_EQ(tree.balanceSplits(), 0u);
}

TEST(Octree, RefusesBeyondTheLeafLimit) {
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  OctreeOptions o;
  o.maxLeaves = 1000;
  EXPECT_THROW(BalancedOctree<3>(cube, [](const AABB<3>&) { return 0.01; }, o), LimitError);
}

/// The tree of octree.h by its definition, node by node and without shortcuts: every node's
/// class and lower bound evaluated, the 2:1 balance iterated to its fixed point by brute force.
template <int D>
class ReferenceOctree {
 public:
  /// @param rootSide the root cube's side (at the domain's lower corner), as the tree under test's
  ReferenceOctree(const CsgDomain<D>& domain, const std::function<double(const AABB<D>&)>& lowerBound, int L,
                  double rootSide)
      : domain_(domain), rootLo_(domain.bounds().lo), rootSide_(rootSide) {
    split(0, 0, lowerBound, L);
    balance();
    if (splits_.empty() && classOf(0, 0) != BoxClass::Outside)
      leaves.push_back({0, 0, classOf(0, 0) == BoxClass::Inside});
    for (const auto& [level, code] : splits_)
      for (int c = 0; c < (1 << D); ++c) {
        const std::uint64_t child = code << D | std::uint64_t(c);
        const BoxClass cls = classOf(level + 1, child);
        if (cls != BoxClass::Outside && !splits_.count({level + 1, child}))
          leaves.push_back(
              {child << (D * (kMaxTreeLevel - level - 1)), std::uint64_t(level + 1), cls == BoxClass::Inside});
      }
    std::sort(leaves.begin(), leaves.end(), [](const OctreeLeaf& a, const OctreeLeaf& b) { return a.code < b.code; });
  }

  OctreeLeaves leaves;  ///< Morton order
  std::size_t balanceNodes = 0;    ///< split by the balance only

 private:
  AABB<D> box(int level, std::uint64_t code) const {
    const double s = rootSide_ / double(std::uint64_t{1} << level);
    const ICoord<D> c = mortonDecode<D>(code);
    AABB<D> b;
    for (int i = 0; i < D; ++i) {
      b.lo[i] = rootLo_[i] + s * c[i];
      b.hi[i] = b.lo[i] + s;
    }
    return b;
  }
  /// The classification, inherited below an Inside or Outside ancestor.
  BoxClass classOf(int level, std::uint64_t code) {
    auto it = classes_.find({level, code});
    if (it != classes_.end()) return it->second;
    BoxClass cls = level == 0 ? domain_.classify(box(0, 0)) : classOf(level - 1, code >> D);
    if (level > 0 && cls == BoxClass::Boundary) cls = domain_.classify(box(level, code));
    return classes_[{level, code}] = cls;
  }
  void split(int level, std::uint64_t code, const std::function<double(const AABB<D>&)>& lowerBound, int L) {
    if (classOf(level, code) == BoxClass::Outside || level == kMaxTreeLevel) return;
    const double s = rootSide_ / double(std::uint64_t{1} << level);
    if (!(lowerBound(box(level, code)) < std::sqrt(double(D)) / L * s)) return;
    splits_.insert({level, code});
    for (int c = 0; c < (1 << D); ++c) split(level + 1, code << D | std::uint64_t(c), lowerBound, L);
  }
  void balance() {
    for (bool changed = true; changed;) {
      changed = false;
      const std::vector<std::pair<int, std::uint64_t>> current(splits_.begin(), splits_.end());
      for (const auto& [level, code] : current) {
        if (level == 0) continue;
        for (int a = 0; a < (1 << D); ++a) {
          const std::uint64_t child = code << D | std::uint64_t(a);
          if (classOf(level + 1, child) == BoxClass::Outside) continue;
          const ICoord<D> cc = mortonDecode<D>(child);
          for (int offset = 0; offset < (D == 3 ? 27 : 9); ++offset) {
            ICoord<D> n;
            bool valid = true;
            for (int i = 0, o = offset; i < D; ++i, o /= 3) {
              const long v = long(cc[i]) + o % 3 - 1;
              valid = valid && v >= 0 && v < (long(1) << (level + 1));
              n[i] = std::uint32_t(v);
            }
            if (!valid) continue;
            const std::uint64_t p = mortonEncode<D>(n) >> (2 * D);
            if (classOf(level - 1, p) == BoxClass::Outside || splits_.count({level - 1, p})) continue;
            for (int l = level - 1; l >= 0 && splits_.insert({l, p >> (D * (level - 1 - l))}).second; --l)
              ++balanceNodes;
            changed = true;
          }
        }
      }
    }
  }

  const CsgDomain<D>& domain_;
  Vec<D> rootLo_;
  double rootSide_;
  std::map<std::pair<int, std::uint64_t>, BoxClass> classes_;
  std::set<std::pair<int, std::uint64_t>> splits_;
};

testing::AssertionResult sameLeaves(const OctreeLeaves& got, const OctreeLeaves& want) {
  for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i)
    if (got[i].code != want[i].code || got[i].level != want[i].level || got[i].inside != want[i].inside)
      return testing::AssertionFailure() << "leaf " << i << ": code " << got[i].code << " level " << int(got[i].level)
                                         << " inside " << got[i].inside << ", expected code " << want[i].code
                                         << " level " << int(want[i].level) << " inside " << want[i].inside;
  if (got.size() != want.size())
    return testing::AssertionFailure() << got.size() << " leaves, expected " << want.size();
  return testing::AssertionSuccess();
}

/// Leaves that share a face, edge or corner differ by at most one level (all pairs).
template <int D>
testing::AssertionResult balancedByBruteForce(const BalancedOctree<D>& tree) {
  const auto& leaves = tree.leaves();
  std::vector<AABB<D>> boxes;
  for (const auto& leaf : leaves) boxes.push_back(tree.leafBox(leaf));
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j) {
      bool touch = true;
      for (int k = 0; k < D; ++k)
        touch = touch && boxes[i].lo[k] <= boxes[j].hi[k] + 1e-12 && boxes[j].lo[k] <= boxes[i].hi[k] + 1e-12;
      if (touch && std::abs(int(leaves[i].level) - int(leaves[j].level)) > 1)
        return testing::AssertionFailure() << "leaves " << i << " (level " << int(leaves[i].level) << ") and " << j
                                           << " (level " << int(leaves[j].level) << ") touch";
    }
  return testing::AssertionSuccess();
}

/// A box with a spherical hole and a steep grading (2.5) around a point on the hole's surface:
/// the balance has work to do where some children are Outside.
template <int D>
struct SteepScene {
  std::unique_ptr<CsgDomain<D>> domain;
  FieldPtr<D> field;
};
template <int D>
SteepScene<D> steepScene(std::mt19937_64& rng, double cap) {
  std::uniform_real_distribution<double> u(0, 1);
  const Vec<D> c = uniformIn(AABB<D>{Vec<D>::filled(0.3), Vec<D>::filled(0.7)}, rng);
  const double r = 0.2 + 0.15 * u(rng);
  Vec<D> direction;
  for (int i = 0; i < D; ++i) direction[i] = u(rng) - 0.5;
  SteepScene<D> scene;
  const AABB<D> box{Vec<D>::filled(0.05), Vec<D>::filled(0.95)};
  scene.domain = std::make_unique<CsgDomain<D>>(makeOp<D>(CsgOp::Difference, {boxNode(box), makeSphere<D>(c, r)}));
  std::vector<FieldPtr<D>> terms;
  terms.push_back(makeConstantField<D>(cap));
  terms.push_back(makePointFeature<D>(c + (r / norm(direction)) * direction, cap / 40, 2.5));
  scene.field = makeMinField<D>(std::move(terms));
  return scene;
}

/// The fast tree (both constructors, 1 and 2 threads) against the reference on random scenes;
/// the blocks of a few levels together hold exactly the whole tree's leaves.
template <int D>
void compareWithReference(std::uint64_t sceneSeed, double cap, int L, bool steep, std::size_t& balanceNodes) {
  std::mt19937_64 rng(sceneSeed);
  SteepScene<D> scene;
  if (steep) {
    scene = steepScene<D>(rng, cap);
  } else {
    scene.domain = std::make_unique<CsgDomain<D>>(randomDomain<D>(rng));
    scene.field = randomSpacing<D>(rng, cap);
  }
  const CsgDomain<D>& domain = *scene.domain;
  const FieldPtr<D>& field = scene.field;
  const auto lowerBound = [&](const AABB<D>& b) { return field->bounds(b).lo; };
  const ReferenceOctree<D> reference(domain, lowerBound, L, octreeRootSide(domain, *field, 1.0, L));
  ASSERT_GT(reference.leaves.size(), 20u);
  balanceNodes += reference.balanceNodes;
  OctreeOptions o;
  o.oversampling = L;
  o.threads = 2;
  const BalancedOctree<D> fast(domain, *field, 1.0, o);
  EXPECT_TRUE(sameLeaves(fast.leaves(), reference.leaves)) << "field bounds, 2 threads";
  EXPECT_EQ(fast.stats().balanceNodes, reference.balanceNodes);
  EXPECT_TRUE(balancedByBruteForce(fast));
  o.threads = 1;
  EXPECT_TRUE(sameLeaves(BalancedOctree<D>(domain, *field, 1.0, o).leaves(), reference.leaves)) << "1 thread";
  o.rootSide = fast.rootSide();
  EXPECT_TRUE(sameLeaves(BalancedOctree<D>(domain, lowerBound, o).leaves(), reference.leaves)) << "lower bound only";
  o.rootSide = 0;
  for (const OctreeLeaf& leaf : fast.leaves()) ASSERT_GE(int(leaf.level), fast.coarsestLeafLevel());
  int shallowest = kMaxTreeLevel;
  for (const OctreeLeaf& leaf : fast.leaves()) shallowest = std::min(shallowest, int(leaf.level));
  EXPECT_EQ(fast.shallowestLeafLevel(), shallowest);

  for (int level = 1; level <= std::min(fast.coarsestLeafLevel(), D == 3 ? 2 : 3); ++level) {
    OctreeLeaves joined;
    o.blockLevel = level;
    for (std::uint64_t code = 0; code < (std::uint64_t{1} << (D * level)); ++code) {
      o.blockCode = code;
      const BalancedOctree<D> block(domain, *field, 1.0, o);
      for (const OctreeLeaf& leaf : block.leaves()) ASSERT_EQ(leaf.code >> (D * (kMaxTreeLevel - level)), code);
      joined.insert(joined.end(), block.leaves().begin(), block.leaves().end());
    }
    EXPECT_TRUE(sameLeaves(joined, reference.leaves)) << "the blocks of level " << level;
  }
}

/// 16 random scenes (seeds firstSeed + 1 ...), L = 3 for every fifth, steep spacing for two in
/// three; some scene must need the balance.
template <int D>
void compareWithReferenceOnRandomScenes(std::uint64_t firstSeed, double cap) {
  std::size_t balanceNodes = 0;
  for (std::uint64_t s = 1; s <= 16; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    compareWithReference<D>(firstSeed + s, cap, s % 5 == 0 ? 3 : 2, s % 3 != 0, balanceNodes);
  }
  EXPECT_GT(balanceNodes, 0u) << "no scene needed the balance";
}

TEST(Octree, EqualsTheReferenceOnRandomScenes3D) { compareWithReferenceOnRandomScenes<3>(500, 0.15); }

TEST(Octree, EqualsTheReferenceOnRandomScenes2D) { compareWithReferenceOnRandomScenes<2>(600, 0.03); }

TEST(Octree, ConstantSpacingIsOneUniformBlock) {
  // The root's bounds decide every level: one evaluation, no balance; a sphere's leaves match
  // the reference (its Outside ones dropped).
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  const auto field = makeConstantField<3>(0.05);
  const BalancedOctree<3> tree(cube, *field, 1.0, OctreeOptions{});
  // Leaves of side 0.9 * 2 * 0.05 / sqrt(3) (octreeRootSide: the root is 32 of them), 20 across.
  EXPECT_NEAR(tree.rootSide(), 32 * 0.9 * 2 * 0.05 / std::sqrt(3.0), 1e-15);
  EXPECT_EQ(tree.leaves().size(), 8000u);
  EXPECT_EQ(tree.stats().boundEvaluations, 1u);
  EXPECT_EQ(tree.stats().forcedSplits + 1, tree.stats().internalNodes);
  EXPECT_EQ(tree.coarsestLeafLevel(), 5);
  const CsgDomain<3> ball(makeSphere<3>(Vec<3>::filled(0.5), 0.45));
  const BalancedOctree<3> round(ball, *field, 1.0, OctreeOptions{});
  EXPECT_EQ(round.stats().boundEvaluations, 1u);
  EXPECT_TRUE(sameLeaves(round.leaves(),
                         ReferenceOctree<3>(ball, [](const AABB<3>&) { return 0.05; }, 2, round.rootSide()).leaves));
}

/// Whether the root side is a power of two times the side of the leaves that fill kLeafFill of
/// their threshold where g is constant (L = 2): the tree is aligned on g.
template <int D>
bool rootFits(double rootSide, double g) {
  int exponent = 0;
  return std::frexp(rootSide / (BalancedOctree<D>::kLeafFill * 2 * g / std::sqrt(double(D))), &exponent) == 0.5;
}

/// g = 0.0125 in a slab x < w of the unit cube (square: a box feature of grading 100 rises to the
/// constant 0.02 within 1e-4), 0.02 elsewhere. Seeds per unit volume go as 1 / g^D: the slab holds
/// the most seeds when w = 0.5, the rest when w = 0.05 (0.05 / 0.0125^D < 0.95 / 0.02^D). The
/// leaves of that spacing fill kLeafFill of their threshold: the root is a power of two of them.
/// (Aligned on the smallest g, the bounds' 0.0125, the leaves where g = 0.02 would fill 0.56 and
/// take 4x the candidates in 3D.)
template <int D>
void checkRootSideFitsTheSpacingOfMostSeeds() {
  CsgDomain<D> cube(boxNode(unitBox<D>()));
  for (const double w : {0.5, 0.05}) {
    AABB<D> slab{Vec<D>::filled(-1), Vec<D>::filled(2)};
    slab.hi[0] = w;
    std::vector<FieldPtr<D>> terms;
    terms.push_back(makeConstantField<D>(0.02));
    terms.push_back(makeBoxFeature<D>(slab, 0.0125, 100));
    const auto field = makeMinField<D>(std::move(terms));
    const double rootSide = octreeRootSide(cube, *field, 1.0, 2);
    const double dominant = w == 0.5 ? 0.0125 : 0.02, other = w == 0.5 ? 0.02 : 0.0125;
    EXPECT_TRUE(rootFits<D>(rootSide, dominant)) << "w " << w << ": root " << rootSide;
    EXPECT_FALSE(rootFits<D>(rootSide, other)) << "w " << w << ": root " << rootSide;
    EXPECT_GE(rootSide, 1.0);
    EXPECT_LT(rootSide, 2.0);
  }
}

TEST(Octree, RootSideFitsTheSpacingOfMostSeeds3D) { checkRootSideFitsTheSpacingOfMostSeeds<3>(); }

TEST(Octree, RootSideFitsTheSpacingOfMostSeeds2D) { checkRootSideFitsTheSpacingOfMostSeeds<2>(); }

/// bench/run's graded scene with g halved, on the unit cube: min(0.01, 0.005 + the boundary's
/// grading 0.3 (a box feature per face: the outside's half-space), a point of 0.001). Most seeds
/// have g = 0.01; the graded shell (g in (0.005, 0.01), 0.017 to 0.033 from the faces) holds a
/// tenth of the volume but, sampled at the centres of a regular 16^3 grid, the planes 1/32 from
/// the faces: a third of the samples, and the alignment on the point's 0.001 was predicted best
/// (21.6 candidates per seed against 13.4 on the scene). The leaves where g = 0.01 must fill at
/// least 0.85 of their threshold (0.72 on the point's alignment). (The quadtree's 64^2 centres
/// put an eighth of the samples in the shell, and chose well already.)
template <int D>
void checkRootSideSeesTheVolumeOfAGradedShell() {
  CsgDomain<D> cube(boxNode(unitBox<D>()));
  std::vector<FieldPtr<D>> terms;
  terms.push_back(makeConstantField<D>(0.01));
  for (int k = 0; k < D; ++k)
    for (const bool upper : {false, true}) {
      AABB<D> outside{Vec<D>::filled(-1), Vec<D>::filled(2)};
      (upper ? outside.lo : outside.hi)[k] = upper ? 1.0 : 0.0;
      terms.push_back(makeBoxFeature<D>(outside, 0.005, 0.3));
    }
  terms.push_back(makePointFeature<D>(Vec<D>::filled(0.3), 0.001, 0.3));
  const auto field = makeMinField<D>(std::move(terms));
  const double rootSide = octreeRootSide(cube, *field, 1.0, 2);
  const double threshold = 2 * 0.01 / std::sqrt(double(D));  // T(0.01) at L = 2
  double leaf = rootSide;
  while (leaf > threshold) leaf /= 2;
  EXPECT_GE(leaf / threshold, 0.85) << "root " << rootSide;
}

TEST(Octree, RootSideSeesTheVolumeOfAGradedShell3D) { checkRootSideSeesTheVolumeOfAGradedShell<3>(); }

TEST(Octree, RootSideSeesTheVolumeOfAGradedShell2D) { checkRootSideSeesTheVolumeOfAGradedShell<2>(); }

/// g = 0.01 in the half x < 0.5 of the unit cube (square), 0.0108 in the other. Aligned on
/// 0.0108, the leaves of both halves fill more (0.972 and 0.9 of their threshold, against 0.9 and
/// 0.833): 21% (2D: 14%) fewer candidates, but the half of g = 0.01 above the fill of the
/// design, where the set gets worse. The root fits 0.01.
template <int D>
void checkRootSideKeepsTheDesignedFillWhereGIsConstant() {
  CsgDomain<D> cube(boxNode(unitBox<D>()));
  AABB<D> half{Vec<D>::filled(-1), Vec<D>::filled(2)};
  half.hi[0] = 0.5;
  std::vector<FieldPtr<D>> terms;
  terms.push_back(makeConstantField<D>(0.0108));
  terms.push_back(makeBoxFeature<D>(half, 0.01, 100));
  const auto field = makeMinField<D>(std::move(terms));
  const double rootSide = octreeRootSide(cube, *field, 1.0, 2);
  EXPECT_TRUE(rootFits<D>(rootSide, 0.01)) << "root " << rootSide;
}

TEST(Octree, RootSideKeepsTheDesignedFillWhereGIsConstant3D) { checkRootSideKeepsTheDesignedFillWhereGIsConstant<3>(); }

TEST(Octree, RootSideKeepsTheDesignedFillWhereGIsConstant2D) { checkRootSideKeepsTheDesignedFillWhereGIsConstant<2>(); }

TEST(Octree, RefusesBlocksBelowTheCoarsestLeafLevel) {
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  const auto field = makeConstantField<3>(0.1);
  OctreeOptions o;
  o.blockLevel = 5;  // the leaves are at level 4
  EXPECT_THROW(BalancedOctree<3>(cube, *field, 1.0, o), std::invalid_argument);
  o.blockLevel = 2;
  o.blockCode = 64;  // level 2 has codes 0 ... 63
  EXPECT_THROW(BalancedOctree<3>(cube, *field, 1.0, o), std::invalid_argument);
}

// More seeds than one worker's block of kept seeds (2 MiB: 65536 seeds) holds: the tiles of
// every block reach the result, in the same order for one worker as for two.
TEST(Generator, SeedsOfManyBlocksMergeTheSameForAnyThreadCount) {
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  const double h = 0.015;
  auto field = makeConstantField<3>(h);
  PointGenerationOptions o;
  o.seed = 5;
  o.threads = 1;
  const auto one = generateWellSpacedPoints(cube, *field, 1.0, o);
  o.threads = 2;
  const auto two = generateWellSpacedPoints(cube, *field, 1.0, o);
  ASSERT_GT(one.points.size(), 2u * 65536);  // one worker fills three blocks
  EXPECT_GE(test::gridSpacingRatio(one.points, one.spacing, h), 1.0);
  ASSERT_EQ(one.points.size(), two.points.size());
  for (std::size_t i = 0; i < one.points.size(); ++i) {
    ASSERT_EQ(one.points[i], two.points[i]) << "seed " << i;
    ASSERT_EQ(one.spacing[i], h);
  }
}

/// generateWellSpacedPointsStreamed's seeds gathered, with its statistics.
template <int D>
PointGenerationResult<D> generateStreamed(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                                          const PointGenerationOptions& options,
                                          const FixedSeeds<D>& fixed = FixedSeeds<D>{}) {
  PointGenerationResult<D> r;
  r.stats = generateWellSpacedPointsStreamed<D>(domain, field, scale, options, fixed,
                                                [&](const SpacedPoint<D>* seeds, std::size_t n) {
                                                  for (std::size_t i = 0; i < n; ++i) {
                                                    r.points.push_back(seeds[i].x);
                                                    r.spacing.push_back(seeds[i].g);
                                                  }
                                                });
  return r;
}

/// The same seeds in the same order, and the same counts.
template <int D>
void expectSameGeneration(const PointGenerationResult<D>& want, const PointGenerationResult<D>& got) {
  ASSERT_EQ(want.points.size(), got.points.size());
  ASSERT_EQ(got.points.size(), got.spacing.size());
  for (std::size_t i = 0; i < want.points.size(); ++i) {
    ASSERT_EQ(want.points[i], got.points[i]) << "seed " << i;
    ASSERT_EQ(want.spacing[i], got.spacing[i]) << "seed " << i;
  }
  const PointGenerationStats &a = want.stats, &b = got.stats;
  EXPECT_EQ(a.octreeLeaves, b.octreeLeaves);
  EXPECT_EQ(a.balanceSplits, b.balanceSplits);
  EXPECT_EQ(a.unresolvedLeaves, b.unresolvedLeaves);
  EXPECT_EQ(a.octreeDepth, b.octreeDepth);
  EXPECT_EQ(a.candidatesGenerated, b.candidatesGenerated);
  EXPECT_EQ(a.candidates, b.candidates);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.fixedPoints, b.fixedPoints);
  EXPECT_EQ(a.tiles, b.tiles);
  EXPECT_EQ(a.tileLevel, b.tileLevel);
  EXPECT_EQ(a.haloSeeds, b.haloSeeds);
  EXPECT_EQ(a.maxSpacing, b.maxSpacing);
}

/// Random scenes generated in memory and streamed: with the default blocks on 2 threads, and
/// with blocks of a few hundred leaves (many blocks: tiles with neighbours in other blocks) on 1
/// and 2 threads.
template <int D>
void compareStreamedOnRandomScenes(std::uint64_t firstSeed, double cap) {
  std::uint64_t manyBlocks = 0, twoBlockerGapSeeds = 0;
  for (std::uint64_t s = firstSeed; s < firstSeed + 6; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    Run<D> run = runScene<D>(s, cap, 2, 3 + s);
    PointGenerationOptions o;
    o.seed = 3 + s;
    o.threads = 2;
    expectSameGeneration(run.result, generateStreamed(*run.domain, *run.field, run.scale, o));
    o.blockLeaves = 300;
    for (const int threads : {1, 2}) {
      SCOPED_TRACE("small blocks, threads " + std::to_string(threads));
      o.threads = threads;
      const PointGenerationResult<D> streamed = generateStreamed(*run.domain, *run.field, run.scale, o);
      expectSameGeneration(run.result, streamed);
      manyBlocks += streamed.stats.blocks >= 8;
    }
    // The gap filling with two blockers too, in small blocks.
    o.gapFilling = GapFilling::TwoBlockers;
    o.threads = 2;
    const PointGenerationResult<D> twoBlockers = generateWellSpacedPoints(*run.domain, *run.field, run.scale, o);
    expectSameGeneration(twoBlockers, generateStreamed(*run.domain, *run.field, run.scale, o));
    twoBlockerGapSeeds += twoBlockers.stats.gapSeeds;
  }
  EXPECT_GE(manyBlocks, 6u) << "too few scenes cut into many blocks";
  EXPECT_GT(twoBlockerGapSeeds, 0u);
}

/// The gap filling leaves fewer points free (no seed conflicts with them: a maximal set of all
/// points would have none): random domains with spacing graded everywhere (two point features,
/// no constant cap), with and without it; probes in the interior (beyond twice g from the
/// boundary, where candidates are not cut off) tested against every seed. Its seeds keep the
/// guarantees (spacing, coverage, membership).
template <int D>
void checkGapFillingOnRandomScenes(std::uint64_t firstSeed, double size, int probesPerScene, GapFilling mode) {
  std::uint64_t probes = 0, freeWith = 0, freeWithout = 0, gapSeeds = 0;
  for (std::uint64_t s = firstSeed; s < firstSeed + 6; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    std::mt19937_64 rng(s);
    std::uniform_real_distribution<double> u(0, 1);
    CsgNode<D> domain = randomDomain<D>(rng);
    std::vector<FieldPtr<D>> terms;
    for (int k = 0; k < 2; ++k)
      terms.push_back(makePointFeature<D>(uniformIn(unitBox<D>(), rng), size * (1 + u(rng)), 0.1 + 0.3 * u(rng)));
    PointGenerationOptions o;
    o.seed = 7;
    o.threads = 2;
    o.gapFilling = mode;
    const Run<D> run = runOn<D>(std::move(domain), makeMinField<D>(std::move(terms)), o);
    o.gapFilling = GapFilling::Off;
    const PointGenerationResult<D> plain = generateWellSpacedPoints(*run.domain, *run.field, run.scale, o);
    EXPECT_EQ(plain.stats.gapSeeds, 0u);
    EXPECT_GT(run.result.points.size(), plain.points.size());
    gapSeeds += run.result.stats.gapSeeds;
    std::mt19937_64 probeRng(s);
    checkGuarantees(run, probeRng);
    const auto isFree = [&](const PointGenerationResult<D>& r, const Vec<D>& x, double gx) {
      for (std::size_t i = 0; i < r.points.size(); ++i)
        if (conflictDistance2(r.points[i], x) < conflictRadius2(r.spacing[i], gx)) return false;
      return true;
    };
    const AABB<D> box = run.domain->bounds();
    for (int k = 0; k < probesPerScene; ++k) {
      const Vec<D> x = uniformIn(box, probeRng);
      const double gx = run.scale * run.field->value(x);
      if (run.domain->signedBound(x) > -2 * gx) continue;
      ++probes;
      freeWith += isFree(run.result, x, gx);
      freeWithout += isFree(plain, x, gx);
    }
  }
  std::printf("gap filling D=%d: %llu gap seeds; free probes %llu -> %llu of %llu\n", D, (unsigned long long)gapSeeds,
              (unsigned long long)freeWithout, (unsigned long long)freeWith, (unsigned long long)probes);
  EXPECT_GT(freeWithout, 30u);
  EXPECT_LT(3 * freeWith, freeWithout);
}

// 3D sets have fewer gaps per probe: more probes keep enough free ones without gap filling.
TEST(Generator, GapFillingLeavesFewerFreePoints3D) {
  checkGapFillingOnRandomScenes<3>(300, 0.01, 80000, GapFilling::OneBlocker);
}

TEST(Generator, GapFillingLeavesFewerFreePoints2D) {
  checkGapFillingOnRandomScenes<2>(320, 0.002, 30000, GapFilling::OneBlocker);
}

TEST(Generator, TwoBlockerGapFillingLeavesFewerFreePoints3D) {
  checkGapFillingOnRandomScenes<3>(300, 0.01, 80000, GapFilling::TwoBlockers);
}

TEST(Generator, TwoBlockerGapFillingLeavesFewerFreePoints2D) {
  checkGapFillingOnRandomScenes<2>(320, 0.002, 30000, GapFilling::TwoBlockers);
}

/// Random scenes, with constant spacing and with the random formulas (whose constant parts have
/// lattice tiles too), selected by strike-out (lattices and buckets) and through the seed grid
/// alone: the same seeds to the bit.
template <int D>
void compareStrikeSelectionOnRandomScenes(std::uint64_t firstSeed, double cap) {
  std::uint64_t latticeTiles = 0, otherTiles = 0, twoBlockerGapSeeds = 0;
  for (std::uint64_t s = firstSeed; s < firstSeed + 12; ++s) {
    SCOPED_TRACE("scene seed " + std::to_string(s));
    std::mt19937_64 rng(s);
    const CsgDomain<D> domain(randomDomain<D>(rng));
    const FieldPtr<D> constant = makeConstantField<D>(cap * (0.5 + 0.01 * double(s % 7)));
    const FieldPtr<D> graded = randomSpacing<D>(rng, cap);
    for (const SpacingField<D>* field : {constant.get(), graded.get()}) {
      const double alpha = boundLipschitz(*field, domain.bounds()).alpha;
      const double scale = alpha >= 0.4 ? 0.4 / alpha : 1;
      // Every other scene fills gaps with two blockers too.
      PointGenerationOptions o;
      o.seed = 11 + s;
      o.threads = 2;
      o.gapFilling = s % 2 == 0 ? GapFilling::OneBlocker : GapFilling::TwoBlockers;
      const PointGenerationResult<D> lattice = generateWellSpacedPoints(domain, *field, scale, o);
      o.strikeSelection = false;
      const PointGenerationResult<D> grid = generateWellSpacedPoints(domain, *field, scale, o);
      EXPECT_EQ(grid.stats.latticeTiles, 0u);
      latticeTiles += lattice.stats.latticeTiles;
      otherTiles += lattice.stats.tiles - lattice.stats.latticeTiles;
      twoBlockerGapSeeds += o.gapFilling == GapFilling::TwoBlockers ? lattice.stats.gapSeeds : 0;
      expectSameGeneration(grid, lattice);
    }
  }
  EXPECT_GT(latticeTiles, 100u);
  EXPECT_GT(otherTiles, 100u);
  EXPECT_GT(twoBlockerGapSeeds, 100u);
}

TEST(Generator, StrikeSelectionGivesTheSeedGridsSeeds3D) { compareStrikeSelectionOnRandomScenes<3>(90, 0.06); }

TEST(Generator, StrikeSelectionGivesTheSeedGridsSeeds2D) { compareStrikeSelectionOnRandomScenes<2>(120, 0.015); }

TEST(StreamedGenerator, EqualsInMemoryOnRandomScenes3D) { compareStreamedOnRandomScenes<3>(40, 0.07); }

TEST(StreamedGenerator, EqualsInMemoryOnRandomScenes2D) { compareStreamedOnRandomScenes<2>(60, 0.02); }

// Fixed seeds lead both; the cube cut into blocks of eight tiles (2 x 2 x 2: a tile depends on
// tiles up to 2^D - 1 tiles away, across several blocks) and into blocks of one tile.
TEST(StreamedGenerator, EqualsInMemoryWithFixedSeedsAndManyBlocks) {
  CsgDomain<3> cube(boxNode(unitBox<3>()));
  // Leaves of side 0.9 * 2 * h / sqrt(3), a hair above 1/64: the root is 64 of them, 512 tiles.
  const double h = 0.01504;
  auto field = makeConstantField<3>(h);
  const FixedSeeds<3> fixed = latticePlane(h, 1, 0.3);
  PointGenerationOptions o;
  o.seed = 11;
  const auto want = generateWellSpacedPoints(cube, *field, 1.0, o, fixed);
  ASSERT_EQ(want.stats.tiles, 512u);
  for (const auto& [blockLeaves, blocks] : {std::pair{20000u, 64u}, std::pair{5000u, 512u}})
    for (const int threads : {1, 2}) {
      SCOPED_TRACE("block leaves " + std::to_string(blockLeaves) + ", threads " + std::to_string(threads));
      o.blockLeaves = blockLeaves;
      o.threads = threads;
      const PointGenerationResult<3> streamed = generateStreamed(cube, *field, 1.0, o, fixed);
      EXPECT_EQ(streamed.stats.blocks, blocks);
      expectSameGeneration(want, streamed);
    }
  EXPECT_THROW(generateStreamed(cube, *field, 1.0, o, FixedSeeds<3>{{Vec<3>{}}, {}}), std::invalid_argument);
  o.maxPoints = 1000;
  EXPECT_THROW(generateStreamed(cube, *field, 1.0, o), LimitError);
}

// The filter's seed grid answers what a scan of all seeds answers (whether one conflicts, how
// many up to 3, and which when up to 2 do), with the same arithmetic: seeds of many spacing
// classes (also above the queries' gTop), crowded cells (lists beyond the
// cell's in-place seeds), queries beyond the grids' margins and at distances within rounding of
// the conflict distance.
TEST(TileSeedGrid, ConflictsAgreeWithAScanOfAllSeeds) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(0, 1);
  // The seeds that conflict.
  auto scan = [](const std::vector<SpacedPoint<3>>& seeds, const Vec<3>& p, double g) {
    std::vector<SpacedPoint<3>> found;
    for (const SpacedPoint<3>& s : seeds) {
      double d2 = 0;
      for (int a = 0; a < 3; ++a) d2 += (s.x[a] - p[a]) * (s.x[a] - p[a]);
      const double m = std::min(g, s.g);
      if (d2 < m * m) found.push_back(s);
    }
    return found;
  };
  const auto sameSeed = [](const SpacedPoint<3>& a, const SpacedPoint<3>& b) { return a.x == b.x && a.g == b.g; };
  TileSeedGrid<3> grid;  // reused across rounds, as a filter worker reuses it across tiles
  int agreedConflicts = 0, agreedFree = 0, agreedSole = 0, agreedPair = 0;
  for (int round = 0; round < 12; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const double gTop = 0.02 + 0.08 * u(rng);
    const double spread = round % 3 == 0 ? 1.0 : 0.1 + u(rng);  // g from gTop down to gTop 0.01^spread
    grid.reset(gTop);
    std::vector<SpacedPoint<3>> seeds;
    const Vec<3> crowd{{u(rng), u(rng), u(rng)}};
    for (int i = 0; i < 600; ++i) {
      Vec<3> x{{u(rng), u(rng), u(rng)}};
      if (i % 3 == 0)
        for (int a = 0; a < 3; ++a) x[a] = crowd[a] + 0.01 * (u(rng) - 0.5);
      const double g = i % 50 == 0 ? gTop * (1 + 2 * u(rng)) : gTop * std::pow(0.01, spread * u(rng));
      seeds.push_back({x, g});
      grid.announce(AABB<3>{x, x}, g, g, 1);
    }
    grid.layOut();
    for (const SpacedPoint<3>& s : seeds) grid.insert(s.x, s.g);
    for (int k = 0; k < 3000; ++k) {
      const double g = gTop * std::pow(0.01, spread * u(rng));
      Vec<3> p;
      if (k % 4 == 0) {  // at the conflict distance of a seed, give or take rounding
        const SpacedPoint<3>& s = seeds[rng() % seeds.size()];
        const double d = std::min(g, s.g) * (1 + (double(rng() % 5) - 2) * 1e-16);
        Vec<3> dir{{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5}};
        p = s.x + (d / norm(dir)) * dir;
      } else {
        for (int a = 0; a < 3; ++a) p[a] = -0.3 + 1.6 * u(rng);  // also beyond every grid
      }
      const std::vector<SpacedPoint<3>> expectedSeeds = scan(seeds, p, g);
      const int expectedCount = std::min(int(expectedSeeds.size()), 3);
      const bool expected = expectedCount > 0;
      ASSERT_EQ(grid.conflicts(p, g), expected) << "query " << k;
      SpacedPoint<3> found[2];
      ASSERT_EQ(grid.collectConflicts(p, g, found, 2), expectedCount) << "query " << k;
      if (expectedCount <= 2) {  // the same seeds, in any order
        for (int f = 0; f < expectedCount; ++f)
          ASSERT_TRUE(std::any_of(expectedSeeds.begin(), expectedSeeds.end(),
                                  [&](const SpacedPoint<3>& e) { return sameSeed(e, found[f]); }))
              << "query " << k;
        if (expectedCount == 2) {
          ASSERT_FALSE(sameSeed(found[0], found[1])) << "query " << k;
        }
        agreedSole += expectedCount == 1;
        agreedPair += expectedCount == 2;
      }
      (expected ? agreedConflicts : agreedFree) += 1;
    }
  }
  // Both answers were asked for many times.
  EXPECT_GT(agreedConflicts, 5000);
  EXPECT_GT(agreedFree, 5000);
  EXPECT_GT(agreedSole, 2000);
  EXPECT_GT(agreedPair, 100);
  EXPECT_GT(agreedConflicts - agreedSole - agreedPair, 500);
  // A seed must lie where its class was announced.
  grid.reset(0.1);
  grid.announce(AABB<3>{Vec<3>::filled(0), Vec<3>::filled(1)}, 0.1, 0.1, 1);
  grid.layOut();
  EXPECT_THROW(grid.insert(Vec<3>::filled(2), 0.1), std::logic_error);
}

// The lattice's strike-out answers what conflictDistance2 answers for every candidate, with each
// row kernel: lattices of many sides and cell sizes (reused, as a filter worker reuses them),
// seeds inside and around the lattice, and seeds at the conflict distance of a candidate, give
// or take rounding (where the float lanes must leave the answer to the exact test).
template <int D>
void checkLatticeStrikes(std::uint64_t seed) {
  using Lattice = CandidateLattice<D>;
  std::vector<typename Lattice::Lanes> kernels{Lattice::Lanes::Sse4};
  if (Lattice::widestLanes() == Lattice::Lanes::Avx8) kernels.push_back(Lattice::Lanes::Avx8);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Lattice lattice;
  int conflicts = 0, borderline = 0;
  for (const auto kernel : kernels)
    for (int round = 0; round < 40; ++round) {
      SCOPED_TRACE("kernel " + std::to_string(int(kernel)) + ", round " + std::to_string(round));
      const int side = 1 + int(rng() % 24);
      const double cell = 1e-3 + 0.1 * u(rng);
      Vec<D> lo;
      for (int k = 0; k < D; ++k) lo[k] = 10 * (u(rng) - 0.5);
      const double g = cell * (0.5 + 2.45 * u(rng));  // the candidates' spacing: reach 1 to 3
      lattice.reset(lo, cell, side, g);
      std::size_t cells = 1;
      for (int k = 0; k < D; ++k) cells *= std::size_t(side);
      std::vector<SpacedPoint<D>> candidates;
      std::vector<std::uint32_t> cellOfCandidate;
      for (std::uint32_t c = 0; c < cells; ++c) {
        if (u(rng) < 0.2) continue;  // empty cells too
        Vec<D> x;
        for (int k = 0, rest = int(c); k < D; ++k, rest /= side) x[k] = lo[k] + cell * (rest % side + u(rng));
        lattice.place(c, x, std::uint32_t(candidates.size()));
        candidates.push_back({x, 0});
        cellOfCandidate.push_back(c);
      }
      std::vector<bool> live(candidates.size(), true);
      for (int strike = 0; strike < 60; ++strike) {
        const double seedG = cell * (0.05 + 4 * u(rng));  // below and above g
        const double m = std::min(seedG, g);
        Vec<D> s;
        if (strike % 3 == 0 && !candidates.empty()) {  // at the conflict distance of a candidate
          const Vec<D>& p = candidates[rng() % candidates.size()].x;
          Vec<D> direction;
          for (int k = 0; k < D; ++k) direction[k] = u(rng) - 0.5;
          s = p + (m * (1 + (double(rng() % 5) - 2) * 1e-16) / norm(direction)) * direction;
        } else {
          constexpr int kAround = Lattice::kMaxReach + 1;  // cells beyond the lattice, also beyond every reach
          for (int k = 0; k < D; ++k) s[k] = lo[k] + cell * ((side + 2 * kAround) * u(rng) - kAround);
        }
        lattice.strikeOut({s, seedG}, candidates.data(), kernel);
        for (std::size_t i = 0; i < candidates.size(); ++i) {
          const double d2 = conflictDistance2(s, candidates[i].x);
          if (d2 < m * m && live[i]) {
            live[i] = false;
            ++conflicts;
          }
          borderline += std::abs(d2 - m * m) < 1e-9 * m * m;
          ASSERT_EQ(lattice.live(cellOfCandidate[i]), live[i]) << "strike " << strike << ", candidate " << i;
        }
      }
    }
  // Per kernel: about 17000 conflicts in 3D, 5000 in 2D, and 780 at the conflict distance.
  const int kernelCount = int(kernels.size());
  EXPECT_GT(conflicts, (D == 3 ? 10000 : 3000) * kernelCount);
  EXPECT_GT(borderline, 400 * kernelCount);  // the exact test was asked
  // Its scans hold (2 kMaxReach + 1)^D cells at most: a spacing of 3.5 cells would reach 4.
  try {
    lattice.reset(Vec<D>{}, 1, 4, 3.5);
    ADD_FAILURE() << "expected a refusal";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "lattice strike: expected a reach in [0, 3] cells, got 4");
  }
}

TEST(CodeIndex, GroupsItemsByCodeAsABruteForceScanDoes) {
  // Both layouts: codes over a range small beside the items (the dense table) and over a range
  // far beyond them (the sorted items), with empty codes, repeated codes and lookups past the
  // range; each against the items of the code by a scan, in ascending order.
  std::mt19937_64 rng(53);
  for (int t = 0; t < 200; ++t) {
    const std::size_t n = std::size_t(rng() % 3000);
    const std::uint64_t codes = t % 2 == 0 ? 1 + rng() % 4096 : (std::uint64_t{1} << 40) + rng() % 1000;
    std::vector<std::uint64_t> codeOf(n);
    // Few distinct codes, so that most lookups hit items: drawn from a small random set.
    std::vector<std::uint64_t> palette(1 + rng() % 64);
    for (std::uint64_t& c : palette) c = rng() % codes;
    for (std::uint64_t& c : codeOf) c = palette[rng() % palette.size()];
    const CodeIndex index(n, codes, [&](std::size_t i) { return codeOf[i]; });
    EXPECT_EQ(index.dense(), t % 2 == 0);
    std::vector<std::uint64_t> asked = palette;
    for (int k = 0; k < 20; ++k) asked.push_back(rng() % codes);
    asked.push_back(codes);
    asked.push_back(codes + 12345);
    for (const std::uint64_t code : asked) {
      std::vector<std::uint32_t> expected;
      for (std::size_t i = 0; i < n; ++i)
        if (codeOf[i] == code) expected.push_back(std::uint32_t(i));
      const auto [first, last] = index.itemsOf(code);
      ASSERT_EQ(std::vector<std::uint32_t>(first, last), expected) << "code " << code << ", trial " << t;
    }
  }
}

TEST(CodeIndex, RefusesACodeOutOfItsRange) {
  try {
    CodeIndex(3, 10, [](std::size_t i) { return std::uint64_t(5 * i); });
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "CodeIndex: code 10 of item 2 is not below the range 10");
  }
}

TEST(SortDistinctKeys, SortsAsStdSortDoes) {
  // The filters' keys (priority << 32 | place): hashed priorities, a few repeated ones (ties
  // broken by place), and priorities crowded into one top bucket (the std::sort fallback).
  std::mt19937_64 rng(47);
  std::vector<std::uint64_t> scratch;
  std::vector<std::uint32_t> counts;
  for (int t = 0; t < 300; ++t) {
    const std::size_t n = std::size_t(rng() % 5000);
    const int kind = t % 3;
    std::vector<std::uint64_t> keys(n);
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t priority = rng() >> 32;
      if (kind == 1) priority %= 7;
      if (kind == 2) priority = 0xfff00000u | (priority & 0xfffffu);
      keys[i] = priority << 32 | i;
    }
    std::shuffle(keys.begin(), keys.end(), rng);
    std::vector<std::uint64_t> expected = keys;
    std::sort(expected.begin(), expected.end());
    sortDistinctKeys(keys, scratch, counts);
    ASSERT_EQ(keys, expected) << "case " << t << ", " << n << " keys";
  }
}

// The buckets' strike-out answers what the conflict test answers for every candidate, and counts
// the strikes (up to 3), keeps the first two strikers and marks deep strikes (within half the
// conflict distance) as a brute force does: graded
// candidates (g over up to 3 octaves, so several classes; clustered in part) reused from round
// to round, seeds inside and around them, above and below their g, and a third at a candidate's
// conflict distance, give or take rounding.
template <int D>
void checkBucketStrikes(std::uint64_t seed, typename CandidateBuckets<D>::Lanes lanes) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  CandidateBuckets<D> buckets;
  int conflicts = 0, twice = 0, thrice = 0, deepStrikes = 0, borderline = 0, classes = 0;
  for (int round = 0; round < 40; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const double gTop = 0.01 + 0.2 * u(rng), octaves = 3 * u(rng);
    Vec<D> lo;
    for (int k = 0; k < D; ++k) lo[k] = 10 * (u(rng) - 0.5);
    const double extent = gTop * (1 + 8 * u(rng));
    std::vector<SpacedPoint<D>> candidates(std::size_t(rng() % 3000));
    double gLow = gTop;
    for (std::size_t i = 0; i < candidates.size(); ++i) {
      const double spread = i % 4 == 0 ? 0.1 : 1;  // a quarter clustered near the lower corner
      for (int k = 0; k < D; ++k) candidates[i].x[k] = lo[k] + extent * spread * u(rng);
      candidates[i].g = gTop * std::exp2(-octaves * u(rng));
      gLow = std::min(gLow, candidates[i].g);
    }
    classes += int(std::log2(gTop / gLow)) + 1;
    buckets.reset(candidates.data(), candidates.size(), gTop, true, 0.5, lanes);
    for (std::size_t i = 0; i < candidates.size(); ++i) {  // each candidate in its slot
      const SpacedPoint<D> at = buckets.at(buckets.slotOf(std::uint32_t(i)));
      ASSERT_EQ(at.x, candidates[i].x) << "candidate " << i;
      ASSERT_EQ(at.g, candidates[i].g) << "candidate " << i;
    }
    std::vector<int> strikes(candidates.size(), 0);
    std::vector<std::uint32_t> striker(candidates.size(), 0), secondStriker(candidates.size(), 0);
    std::vector<char> deep(candidates.size(), 0);
    for (std::uint32_t strike = 0; strike < 60; ++strike) {
      SpacedPoint<D> s;
      s.g = gTop * (0.05 + 2 * u(rng));
      if (strike % 3 == 0 && !candidates.empty()) {  // at the conflict distance of a candidate
        const SpacedPoint<D>& p = candidates[rng() % candidates.size()];
        const double m = std::min(s.g, p.g);
        Vec<D> direction;
        for (int k = 0; k < D; ++k) direction[k] = u(rng) - 0.5;
        s.x = p.x + (m * (1 + (double(rng() % 5) - 2) * 1e-16) / norm(direction)) * direction;
      } else {
        for (int k = 0; k < D; ++k) s.x[k] = lo[k] + (extent + 6 * gTop) * u(rng) - 3 * gTop;
      }
      const std::uint32_t id = 1000 + 7 * strike;
      buckets.strikeOut(s, id);
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        const double d2 = conflictDistance2(s.x, candidates[i].x), m2 = conflictRadius2(s.g, candidates[i].g);
        if (d2 < m2) {
          if (strikes[i] == 0) {
            striker[i] = id;
            ++conflicts;
          }
          if (strikes[i] == 1) secondStriker[i] = id;
          strikes[i] = std::min(strikes[i] + 1, 3);
          twice += strikes[i] == 2;
          thrice += strikes[i] == 3;
          if (d2 < m2 * 0.25) {
            deepStrikes += !deep[i];
            deep[i] = 1;
          }
        }
        borderline += std::abs(d2 - m2) < 1e-9 * m2;
        const std::uint32_t slot = buckets.slotOf(std::uint32_t(i));
        ASSERT_EQ(buckets.strikesAt(slot) == 0, strikes[i] == 0) << "strike " << strike << ", candidate " << i;
        ASSERT_EQ(buckets.strikesAt(slot), strikes[i]) << "strike " << strike << ", candidate " << i;
        if (strikes[i] > 0) {
          ASSERT_EQ(buckets.strikerAt(slot), striker[i]) << "strike " << strike << ", candidate " << i;
        }
        if (strikes[i] > 1) {
          ASSERT_EQ(buckets.secondStrikerAt(slot), secondStriker[i]) << "strike " << strike << ", candidate " << i;
        }
        ASSERT_EQ(buckets.deepAt(slot), deep[i] != 0) << "strike " << strike << ", candidate " << i;
      }
    }
  }
  std::printf(
      "bucket strikes D=%d: %d struck, %d twice, %d thrice, %d deep, %d at the conflict distance, %d classes in 40 rounds\n",
      D, conflicts, twice, thrice, deepStrikes, borderline, classes);
  EXPECT_GT(conflicts, 2000);
  EXPECT_GT(twice, 1000);
  EXPECT_GT(thrice, 1000);
  EXPECT_GT(deepStrikes, 1000);
  EXPECT_GT(borderline, 300);
  EXPECT_GT(classes, 60);  // more than one class per round on average
}

TEST(CandidateBuckets, StrikesOutWhatTheConflictTestFinds3D) {
  checkBucketStrikes<3>(43, CandidateBuckets<3>::widestLanes());
}
TEST(CandidateBuckets, StrikesOutWhatTheConflictTestFinds2D) {
  checkBucketStrikes<2>(44, CandidateBuckets<2>::widestLanes());
}
TEST(CandidateBuckets, EveryKernelStrikesOutWhatTheConflictTestFinds) {
  using Lanes3 = CandidateBuckets<3>::Lanes;
  using Lanes2 = CandidateBuckets<2>::Lanes;
  for (const Lanes3 lanes : {Lanes3::Scalar, Lanes3::Avx2, Lanes3::Avx512}) {
    SCOPED_TRACE("3D kernel " + std::to_string(int(lanes)));
    if (CandidateBuckets<3>::runs(lanes)) checkBucketStrikes<3>(45, lanes);
  }
  for (const Lanes2 lanes : {Lanes2::Scalar, Lanes2::Avx2, Lanes2::Avx512}) {
    SCOPED_TRACE("2D kernel " + std::to_string(int(lanes)));
    if (CandidateBuckets<2>::runs(lanes)) checkBucketStrikes<2>(46, lanes);
  }
}

TEST(CandidateLattice, StrikesOutWhatTheConflictTestFinds3D) { checkLatticeStrikes<3>(41); }
TEST(CandidateLattice, StrikesOutWhatTheConflictTestFinds2D) { checkLatticeStrikes<2>(42); }

// Empty, below a huge page, and over several with an odd element size: every element is
// writable and keeps its value (each thread of the boundary pass writes its own range).
TEST(HugePages, LargeArrayHoldsEveryElement) {
  struct Odd {
    double x[3];
    std::uint32_t tag;
  };
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, std::size_t{300001}}) {
    LargeArray<Odd> a(n);
    ASSERT_EQ(a.size(), n);
    for (std::size_t i = 0; i < n; ++i) a[i] = {{double(i), -double(i), 0.5}, std::uint32_t(i * 7)};
    std::size_t wrong = 0;
    for (std::size_t i = 0; i < n; ++i) wrong += a[i].x[0] != double(i) || a[i].x[1] != -double(i) || a[i].tag != i * 7;
    EXPECT_EQ(wrong, 0u);
    EXPECT_EQ(std::size_t(a.end() - a.begin()), n);
  }
}

/// The point limit's lower bound: the sum over the 16^3 (64^2) boxes of the domain's box that lie
/// inside, of volume / ball(2.5 max g), recomputed here one box after another; the same to the
/// bit for any thread count.
template <int D>
void checkPointsLowerBound() {
  const CsgDomain<D> domain(test::makeBox<D>(Vec<D>::filled(0.1), Vec<D>::filled(0.9)));
  const auto field = makeMinField<D>(
      [] {
        std::vector<FieldPtr<D>> terms;
        terms.push_back(makeConstantField<D>(0.02));
        terms.push_back(makePointFeature<D>(Vec<D>::filled(0.3), 0.002, 0.3));
        return terms;
      }());
  const double scale = 0.9;
  const int cells = D == 3 ? 16 : 64;
  const AABB<D> bounds = domain.bounds();
  const double side = bounds.maxExtent() / cells;
  const double ball = D == 3 ? 4.0 / 3.0 * M_PI : M_PI;
  double expected = 0;
  for (long n = 0; n < std::lround(std::pow(cells, D)); ++n) {
    long rest = n;
    AABB<D> box;
    for (int i = 0; i < D; ++i, rest /= cells) {
      box.lo[i] = bounds.lo[i] + side * double(rest % cells);
      box.hi[i] = box.lo[i] + side;
    }
    if (domain.classify(box) == BoxClass::Inside)
      expected += box.volume() / (ball * std::pow(2.5 * scale * field->bounds(box).hi, D));
  }
  const double one = estimatePointsLowerBound(domain, *field, scale, 1);
  EXPECT_NEAR(one, expected, 1e-12 * expected);
  EXPECT_GT(one, 0);
  EXPECT_EQ(estimatePointsLowerBound(domain, *field, scale, 2), one);
}

TEST(PointLimit, LowerBoundSumsTheBoxesInsideForAnyThreadCount3D) { checkPointsLowerBound<3>(); }

TEST(PointLimit, LowerBoundSumsTheBoxesInsideForAnyThreadCount2D) { checkPointsLowerBound<2>(); }

}  // namespace
}  // namespace wellspaced
