// Surface seeds of the boundary pass, checked independently of the sampler: every seed on its exact
// primitive surface and on the domain's boundary (by the membership oracle), the spacing rule with
// the corner and crease seeds by brute force, coverage of probes drawn uniformly on the boundary
// surfaces, maximality of the filter, determinism, and the whole lower-dimensional pipeline.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <random>

#include "checks.h"
#include "csg_builders.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/sample_sharp_features.h"
#include "wellspaced/generator/sample_surfaces.h"

namespace wellspaced {
namespace {

using test::makeBox;
using test::makeOp;
using test::makeSphere;
using test::v3;


/// Offset of x from the surface s of primitive p, relative to the primitive's size; for box faces
/// also how far x lies outside the face's rectangle.
double surfaceOffset(const CsgNode<3>& p, const SurfaceId& s, const Vec<3>& x) {
  if (p.op == CsgOp::Sphere) return std::abs(distance(x, p.center) - p.radius) / p.radius;
  const int axis = s.face / 2;
  double off = std::abs(x[axis] - (s.face % 2 ? p.box.hi[axis] : p.box.lo[axis]));
  for (int i = 0; i < 3; ++i)
    if (i != axis) off = std::max({off, p.box.lo[i] - x[i], x[i] - p.box.hi[i]});
  return off / p.box.maxExtent();
}

/// The primitive's outward normal at x on its surface s.
Vec<3> outwardNormal(const CsgNode<3>& p, const SurfaceId& s, const Vec<3>& x) {
  if (p.op == CsgOp::Sphere) return (1 / distance(x, p.center)) * (x - p.center);
  Vec<3> n;
  n[s.face / 2] = s.face % 2 ? 1 : -1;
  return n;
}

/// Exactly one side of the surface in the domain, by the membership oracle.
bool onBoundary(const CsgNode<3>& root, const CsgNode<3>& p, const SurfaceId& s, const Vec<3>& x, double eps) {
  const Vec<3> n = eps * outwardNormal(p, s, x);
  return test::member<3>(root, x - n, true) != test::member<3>(root, x + n, true);
}

/// A uniform point on the surface s of primitive p.
Vec<3> uniformOnSurface(const CsgNode<3>& p, const SurfaceId& s, std::mt19937_64& rng) {
  if (p.op == CsgOp::Sphere) {
    std::normal_distribution<double> n(0, 1);
    Vec<3> d = v3(n(rng), n(rng), n(rng));
    return p.center + (p.radius / norm(d)) * d;
  }
  Vec<3> x = test::uniformIn(p.box, rng);
  x[s.face / 2] = s.face % 2 ? p.box.hi[s.face / 2] : p.box.lo[s.face / 2];
  return x;
}

std::vector<SurfaceId> surfacesOf(const CsgNode<3>& p) {
  if (p.op == CsgOp::Sphere) return {{p.primitiveId, -1}};
  std::vector<SurfaceId> faces;
  for (int f = 0; f < 6; ++f) faces.push_back({p.primitiveId, f});
  return faces;
}

double surfaceArea(const CsgNode<3>& p, const SurfaceId& s) {
  if (p.op == CsgOp::Sphere) return 4 * M_PI * p.radius * p.radius;
  const Vec<3> e = p.box.extent();
  return e[(s.face / 2 + 1) % 3] * e[(s.face / 2 + 2) % 3];
}

/// A scene run through the whole lower-dimensional pipeline: corners and creases, then surfaces.
struct Pipeline {
  CsgNode<3> root;
  std::unique_ptr<CsgDomain<3>> domain;
  FieldPtr<3> field;
  double alpha = 0, scale = 1;
  FeatureSeeds lower;
  SurfaceSeeds surfaces;
};

Pipeline runPipeline(const CsgNode<3>& root, FieldPtr<3> field, std::uint64_t seed = 7, int threads = 0) {
  Pipeline run;
  run.root = root;
  run.domain = std::make_unique<CsgDomain<3>>(root);
  run.root = run.domain->root();  // with the primitive ids assigned
  run.field = std::move(field);
  run.alpha = boundLipschitz(*run.field, run.domain->bounds()).alpha;
  run.scale = run.alpha >= 0.4 ? 0.4 / run.alpha : 1;
  run.lower = sampleSharpFeatures(findSharpFeatures(*run.domain), *run.field, run.scale, seed);
  SurfaceSamplingOptions o;
  o.seed = seed;
  o.threads = threads;
  o.keepCandidates = true;
  run.surfaces = sampleSurfaces(*run.domain, *run.field, run.scale, run.lower.seeds, o);
  return run;
}

struct Figures {
  std::size_t lowerSeeds = 0, surfaceSeeds = 0, probes = 0;
  double worstCoverage = 0;  ///< max over probes of dist(probe, seeds) / g(probe), over delta
  double worstSample = 0;    ///< max over probes clear of other surfaces of dist(probe, candidates) / g(probe)
};

/// Every guarantee of the surface seeds, checked by brute force.
Figures checkSurfaceSeeds(const Pipeline& run, int probeCount, std::mt19937_64& rng) {
  Figures fig;
  const CsgDomain<3>& d = *run.domain;
  const auto& sp = run.surfaces.seeds.points;
  const auto& sg = run.surfaces.seeds.spacing;
  const auto& lp = run.lower.seeds.points;
  const auto& lg = run.lower.seeds.spacing;
  fig.lowerSeeds = lp.size();
  fig.surfaceSeeds = sp.size();
  EXPECT_EQ(run.surfaces.unresolvedCells, 0u);
  EXPECT_EQ(sp.size(), sg.size());
  EXPECT_EQ(sp.size(), run.surfaces.surface.size());
  const double eps = 1e-9 * d.bounds().maxExtent();
  // On the exact surface of its primitive and on the boundary, with g of the field.
  for (std::size_t i = 0; i < sp.size(); ++i) {
    const SurfaceId s = run.surfaces.surface[i];
    const CsgNode<3>& p = *d.primitives().at(s.primitive);
    EXPECT_EQ(s.face == -1, p.op == CsgOp::Sphere);
    EXPECT_LE(surfaceOffset(p, s, sp[i]), 1e-6) << "seed " << i;
    EXPECT_TRUE(onBoundary(run.root, p, s, sp[i], eps)) << "seed " << i << " not on the boundary";
    EXPECT_DOUBLE_EQ(sg[i], run.scale * run.field->value(sp[i]));
  }
  // Spacing wherever a surface seed is involved (corners may be closer among themselves).
  for (std::size_t i = 0; i < sp.size(); ++i) {
    for (std::size_t j = i + 1; j < sp.size(); ++j)
      EXPECT_GE(distance(sp[i], sp[j]), std::min(sg[i], sg[j])) << "surface seeds " << i << ", " << j;
    for (std::size_t j = 0; j < lp.size(); ++j)
      EXPECT_GE(distance(sp[i], lp[j]), std::min(sg[i], lg[j])) << "surface seed " << i << ", lower seed " << j;
  }
  // Maximality: every boundary candidate is a seed or conflicts with one.
  std::vector<Vec<3>> all = lp;
  std::vector<double> allG = lg;
  all.insert(all.end(), sp.begin(), sp.end());
  allG.insert(allG.end(), sg.begin(), sg.end());
  EXPECT_EQ(run.surfaces.candidatePoints.size(), run.surfaces.candidates);
  for (const Vec<3>& c : run.surfaces.candidatePoints) {
    const double gc = run.scale * run.field->value(c);
    bool covered = false;
    for (std::size_t j = 0; j < all.size() && !covered; ++j)
      covered = all[j] == c || distance(all[j], c) < std::min(gc, allG[j]);
    EXPECT_TRUE(covered) << "a candidate neither a seed nor in conflict with one";
  }
  // Coverage of probes drawn uniformly on the boundary surfaces (surface picked by area).
  std::vector<std::pair<const CsgNode<3>*, SurfaceId>> surfaces;
  std::vector<double> areas;
  for (const CsgNode<3>* p : d.primitives())
    for (const SurfaceId& s : surfacesOf(*p)) {
      surfaces.push_back({p, s});
      areas.push_back(surfaceArea(*p, s));
    }
  std::discrete_distribution<std::size_t> pick(areas.begin(), areas.end());
  const double delta = 2 + run.scale * run.alpha;
  const double creaseRefinement = SurfaceSamplingOptions{}.creaseRefinement;
  for (int k = 0; k < 50 * probeCount && int(fig.probes) < probeCount; ++k) {
    const auto& [p, s] = surfaces[pick(rng)];
    const Vec<3> x = uniformOnSurface(*p, s, rng);
    if (!onBoundary(run.root, *p, s, x, eps)) continue;
    ++fig.probes;
    const double gx = run.scale * run.field->value(x);
    fig.worstCoverage = std::max(fig.worstCoverage, test::nearestDistance(all, x) / gx / delta);
    // The candidates are a 1-sample of the boundary except within g / creaseRefinement of another
    // primitive's surface (where a cell can be partly hidden and lose its candidate).
    double otherSurface = std::numeric_limits<double>::infinity();
    for (const CsgNode<3>* q : d.primitives())
      if (q != p) otherSurface = std::min(otherSurface, std::abs(primitiveSignedDistance(*q, x)));
    if (otherSurface > gx / creaseRefinement) {
      const double sample = test::nearestDistance(run.surfaces.candidatePoints, x) / gx;
      EXPECT_LE(sample, 1.0) << "no candidate within g of a boundary point";
      fig.worstSample = std::max(fig.worstSample, sample);
    }
  }
  EXPECT_GT(fig.probes, std::size_t(probeCount / 2));
  EXPECT_LE(fig.worstCoverage, 1.0) << "a boundary point farther than (2 + alpha_g) g from every seed";
  return fig;
}

void print(const char* name, const Pipeline& run, const Figures& f) {
  std::printf("%-16s %4zu lower + %4zu surface seeds, %5llu cells, %5llu candidates; over %zu probes: worst "
              "coverage %.3f of (2 + alpha_g) g, worst candidate distance %.3f g\n",
              name, f.lowerSeeds, f.surfaceSeeds, (unsigned long long)run.surfaces.cells,
              (unsigned long long)run.surfaces.candidates, f.probes, f.worstCoverage, f.worstSample);
}

CsgNode<3> unitCube() { return makeBox<3>(v3(0, 0, 0), v3(1, 1, 1)); }

/// The count of seeds on primitive `primitive`, face `face` (any face: -2).
std::size_t seedsOn(const SurfaceSeeds& s, int primitive, int face = -2) {
  std::size_t n = 0;
  for (const SurfaceId& id : s.surface) n += id.primitive == primitive && (face == -2 || id.face == face);
  return n;
}

TEST(SurfaceSeeds, NamedScenesKeepEveryGuarantee) {
  struct Scene {
    const char* name;
    CsgNode<3> root;
  };
  const std::vector<Scene> scenes = {
      {"box", unitCube()},
      {"sphere", makeSphere<3>(v3(0, 0, 0), 0.6)},
      {"box | box", makeOp<3>(CsgOp::Union, {unitCube(), makeBox<3>(v3(1, 0, 0), v3(2, 1, 1))})},
      {"box & sphere", makeOp<3>(CsgOp::Intersection, {unitCube(), makeSphere<3>(v3(0.5, 0.5, 0.5), 0.65)})},
      {"box - sphere", makeOp<3>(CsgOp::Difference, {unitCube(), makeSphere<3>(v3(0.5, 0.5, 1), 0.3)})},
      {"sphere - box", makeOp<3>(CsgOp::Difference, {makeSphere<3>(v3(0, 0, 0), 0.6), makeBox<3>(v3(0, 0, 0), v3(1, 1, 1))})},
      {"sphere | sphere", makeOp<3>(CsgOp::Union, {makeSphere<3>(v3(0, 0, 0), 0.5), makeSphere<3>(v3(0.6, 0, 0), 0.4)})},
  };
  std::mt19937_64 rng(3);
  for (const Scene& scene : scenes) {
    SCOPED_TRACE(scene.name);
    const Pipeline run = runPipeline(scene.root, makeConstantField<3>(0.08));
    print(scene.name, run, checkSurfaceSeeds(run, 3000, rng));
  }
}

TEST(SurfaceSeeds, SharedFaceInsideAUnionGetsNoSeeds) {
  const Pipeline run =
      runPipeline(makeOp<3>(CsgOp::Union, {unitCube(), makeBox<3>(v3(1, 0, 0), v3(2, 1, 1))}), makeConstantField<3>(0.08));
  EXPECT_GT(seedsOn(run.surfaces, 0), 100u);
  EXPECT_GT(seedsOn(run.surfaces, 1), 100u);
  EXPECT_EQ(seedsOn(run.surfaces, 0, 1), 0u);  // +x of the first box
  EXPECT_EQ(seedsOn(run.surfaces, 1, 0), 0u);  // -x of the second
  EXPECT_GT(run.surfaces.cells, run.surfaces.candidates);  // the shared face's candidates were rejected
}

TEST(SurfaceSeeds, PrimitiveInsideAnotherYieldsNothing) {
  // A box and a sphere wholly inside a larger box: their surfaces bound nothing.
  const Pipeline run = runPipeline(
      makeOp<3>(CsgOp::Union, {makeBox<3>(v3(0.2, 0.2, 0.2), v3(0.6, 0.6, 0.6)), unitCube(),
                               makeSphere<3>(v3(0.5, 0.5, 0.5), 0.3)}),
      makeConstantField<3>(0.1));
  EXPECT_EQ(seedsOn(run.surfaces, 0), 0u);
  EXPECT_EQ(seedsOn(run.surfaces, 2), 0u);
  EXPECT_EQ(seedsOn(run.surfaces, 1), run.surfaces.seeds.points.size());
  EXPECT_GT(seedsOn(run.surfaces, 1), 100u);
}

/// A random CSG of two to four boxes and spheres around the unit cube.
CsgNode<3> randomScene(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const Vec<3> lo = v3(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
  const Vec<3> hi = v3(0.7 + 0.3 * u(rng), 0.7 + 0.3 * u(rng), 0.7 + 0.3 * u(rng));
  const CsgNode<3> box = makeBox<3>(lo, hi);
  const Vec<3> c = test::uniformIn(AABB<3>{lo, hi}, rng);
  const CsgNode<3> sphere = makeSphere<3>(c, 0.2 + 0.3 * u(rng));
  // A second box sharing the first one's +x plane, so faces coincide (inside or on the boundary).
  const CsgNode<3> slab = makeBox<3>(v3(hi[0], lo[1] + 0.3 * u(rng), lo[2]), v3(hi[0] + 0.3, hi[1], hi[2] - 0.3 * u(rng)));
  const CsgNode<3> other = makeSphere<3>(hi, 0.15 + 0.2 * u(rng));
  switch (rng() % 8) {
    case 0: return makeOp<3>(CsgOp::Difference, {box, sphere});
    case 1: return makeOp<3>(CsgOp::Union, {box, sphere});
    case 2: return makeOp<3>(CsgOp::Intersection, {box, sphere});
    case 3: return makeOp<3>(CsgOp::Union, {sphere, other});
    case 4: return makeOp<3>(CsgOp::Difference, {makeOp<3>(CsgOp::Union, {box, slab}), sphere});
    case 5: return makeOp<3>(CsgOp::Difference, {makeSphere<3>(c, 0.6), box});
    case 6: return makeOp<3>(CsgOp::Intersection, {box, makeOp<3>(CsgOp::Union, {sphere, slab, other})});
    default: return makeOp<3>(CsgOp::Union, {box, slab, makeOp<3>(CsgOp::Difference, {other, sphere})});
  }
}

/// Constant, or graded towards a point feature under a constant cap.
FieldPtr<3> randomSpacing(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double cap = 0.07 + 0.04 * u(rng);
  if (rng() % 3 == 0) return makeConstantField<3>(cap);
  std::vector<FieldPtr<3>> terms;
  terms.push_back(makeConstantField<3>(cap));
  terms.push_back(makePointFeature<3>(test::uniformIn(AABB<3>{v3(0, 0, 0), v3(1, 1, 1)}, rng), cap * (0.25 + 0.25 * u(rng)),
                                      0.2 + 0.8 * u(rng)));
  return makeMinField<3>(std::move(terms));
}

TEST(SurfaceSeeds, RandomScenesKeepEveryGuarantee) {
  std::mt19937_64 rng(29);
  Figures worst;
  std::size_t seeds = 0;
  for (int scene = 0; scene < 24; ++scene) {
    SCOPED_TRACE("scene " + std::to_string(scene));
    const CsgNode<3> root = randomScene(rng);
    const Pipeline run = runPipeline(root, randomSpacing(rng), 11 + scene);
    const Figures f = checkSurfaceSeeds(run, 1500, rng);
    seeds += f.surfaceSeeds;
    worst.worstCoverage = std::max(worst.worstCoverage, f.worstCoverage);
    worst.worstSample = std::max(worst.worstSample, f.worstSample);
    worst.probes += f.probes;
  }
  std::printf("24 random scenes: %zu surface seeds; over %zu probes: worst coverage %.3f of (2 + alpha_g) g, worst "
              "candidate distance %.3f g\n",
              seeds, worst.probes, worst.worstCoverage, worst.worstSample);
}

/// The worst dist(x, candidates) / g(x) over `probeCount` probes x drawn uniformly on surface s of
/// primitive p, kept if on the boundary and accepted by `where`, against the given candidates.
template <class Where>
double worstCandidateDistance(const Pipeline& run, const std::vector<Vec<3>>& candidates, const SurfaceId& s,
                              int probeCount, std::mt19937_64& rng, const Where& where) {
  const CsgNode<3>& p = *run.domain->primitives()[s.primitive];
  const double eps = 1e-9 * run.domain->bounds().maxExtent();
  double worst = 0;
  int probes = 0;
  for (int k = 0; k < 1000 * probeCount && probes < probeCount; ++k) {
    const Vec<3> x = uniformOnSurface(p, s, rng);
    if (!where(x) || !onBoundary(run.root, p, s, x, eps)) continue;
    ++probes;
    worst = std::max(worst, test::nearestDistance(candidates, x) / (run.scale * run.field->value(x)));
  }
  EXPECT_EQ(probes, probeCount);
  return worst;
}

TEST(SurfaceSeeds, CandidatesSampleAStripBetweenCreasesNarrowerThanG) {
  // The top of the unit cube covered by a box but for a strip of width 0.35 g along x = 1: a cell
  // of size g across the strip would lose its candidate to the covered part half the time; the
  // refinement near other surfaces leaves no point farther than g / creaseRefinement from the
  // covering box without a candidate of the same face within g.
  const double h = 0.1, w = 0.35 * h;
  const Pipeline run = runPipeline(makeOp<3>(CsgOp::Union, {unitCube(), makeBox<3>(v3(0, 0, 1), v3(1 - w, 1, 1.5))}),
                                   makeConstantField<3>(h));
  const double margin = h / SurfaceSamplingOptions{}.creaseRefinement;
  std::vector<Vec<3>> onTop;
  for (const Vec<3>& c : run.surfaces.candidatePoints)
    if (c[2] == 1) onTop.push_back(c);
  std::mt19937_64 rng(4);
  const double worst = worstCandidateDistance(run, onTop, {0, 5}, 4000, rng, [&](const Vec<3>& x) {
    return x[0] > 1 - w + margin;
  });
  EXPECT_LE(worst, 1.0) << "no candidate within g of a point of the strip";
  std::printf("strip of 0.35 g: worst candidate distance %.3f g\n", worst);
}

TEST(SurfaceSeeds, CandidatesSampleTheSphereAtTheCubeMapCorners) {
  // Near the cube's corner directions the radial projection shrinks the cells least in one
  // direction (by 1 / sqrt(3)): the diameter bound must not assume more.
  const double h = 0.05;
  const Pipeline run = runPipeline(makeSphere<3>(v3(0, 0, 0), 1), makeConstantField<3>(h));
  std::mt19937_64 rng(8);
  const double worst = worstCandidateDistance(run, run.surfaces.candidatePoints, {0, -1}, 6000, rng, [](const Vec<3>& x) {
    // Near the eight directions (+-1, +-1, +-1) / sqrt(3), where the cube faces meet.
    return std::abs(std::abs(x[0]) - 1 / std::sqrt(3.0)) < 0.15 && std::abs(std::abs(x[1]) - 1 / std::sqrt(3.0)) < 0.15;
  });
  EXPECT_LE(worst, 1.0) << "no candidate within g of a point of the sphere";
  std::printf("sphere at the cube-map corners: worst candidate distance %.3f g over %llu cells\n", worst,
              (unsigned long long)run.surfaces.cells);
}

TEST(SurfaceSeeds, SameSeedSameSeedsForAnyThreadCountAndOtherSeedOthers) {
  const CsgNode<3> root = makeOp<3>(CsgOp::Difference, {unitCube(), makeSphere<3>(v3(1, 1, 1), 0.5)});
  const Pipeline one = runPipeline(root, makeConstantField<3>(0.05), 5, 1);
  const Pipeline two = runPipeline(root, makeConstantField<3>(0.05), 5, 2);
  ASSERT_GT(one.surfaces.seeds.points.size(), 1000u);
  ASSERT_EQ(one.surfaces.seeds.points, two.surfaces.seeds.points);
  ASSERT_EQ(one.surfaces.seeds.spacing, two.surfaces.seeds.spacing);
  // Another seed for the surfaces alone (the same lower seeds) gives other surface seeds.
  SurfaceSamplingOptions o;
  o.seed = 6;
  const SurfaceSeeds other = sampleSurfaces(*one.domain, *one.field, one.scale, one.lower.seeds, o);
  EXPECT_NE(one.surfaces.seeds.points, other.seeds.points);
}

TEST(SurfaceSeeds, WithTheSharpFeaturesOnBoxMinusSphere) {
  // The unit box minus a ball at its (1, 1, 1) corner: three faces lose a quarter disc, the other
  // three are whole, and the ball's octant inside the box is a concave surface.
  const CsgNode<3> root = makeOp<3>(CsgOp::Difference, {unitCube(), makeSphere<3>(v3(1, 1, 1), 0.5)});
  const double h = 0.06;
  const CsgDomain<3> domain(root);
  const auto field = makeConstantField<3>(h);
  const SharpFeatures features = findSharpFeatures(domain);
  const FeatureSeeds lower = sampleSharpFeatures(features, *field, 1.0, 3);
  SurfaceSamplingOptions o;
  o.seed = 3;
  const SurfaceSeeds s = sampleSurfaces(domain, *field, 1.0, lower.seeds, o);
  // Each face's part holds about its area over the area per seed of a maximal h-spaced set: well
  // within the packing bound (disjoint discs of radius h/2: pi h^2 / 4 each) and the covering bound
  // (discs of radius 2 h: 4 pi h^2 each).
  for (int face = 0; face < 6; ++face) {
    const double area = face % 2 ? 1 - M_PI * 0.25 / 4 : 1;
    EXPECT_GT(double(seedsOn(s, 0, face)), area / (4 * h * h)) << "face " << face;
    EXPECT_LT(double(seedsOn(s, 0, face)), area / (0.5 * h * h)) << "face " << face;
  }
  const double octant = 4 * M_PI * 0.25 / 8;
  EXPECT_GT(double(seedsOn(s, 1)), octant / (4 * h * h));
  for (std::size_t i = 0; i < s.surface.size(); ++i)
    EXPECT_TRUE(s.surface[i].primitive != 1 || unitCube().box.expanded(1e-9).contains(s.seeds.points[i]));
  std::printf("box - corner ball: %zu corners, %zu crease seeds, %zu surface seeds (%zu on the ball)\n",
              features.corners.size(), lower.seeds.points.size() - features.corners.size(), s.seeds.points.size(),
              seedsOn(s, 1));
}

/// The message of the LimitError that sampleSurfaces throws, or "" if it throws none.
std::string limitMessage(const CsgDomain<3>& domain, const SpacingField<3>& field, const SurfaceSamplingOptions& o) {
  try {
    sampleSurfaces(domain, field, 1.0, {}, o);
  } catch (const LimitError& e) {
    return e.what();
  }
  return "";
}

TEST(SurfaceSeeds, RefusesHugeWorkBeforeAndDuringTheRefinement) {
  const CsgDomain<3> cube(unitCube());
  SurfaceSamplingOptions o;
  o.maxCells = 1'000'000;
  // Estimated before the work: area 6 over g^2 / 2 per cell.
  const auto fine = makeConstantField<3>(1e-5);
  EXPECT_EQ(limitMessage(cube, *fine, o),
            "the surfaces need about 1.2e+11 cells, more than the limit 1e+06; coarsen the spacing or raise the limit");
  // Here the estimate (1875 cells at g = 0.08) is below the 3072 made: the running count refuses.
  const auto coarse = makeConstantField<3>(0.08);
  o.maxCells = 2000;
  EXPECT_EQ(limitMessage(cube, *coarse, o), "the surfaces need more than the limit of 2e+03 cells (estimated 1.9e+03); "
                                            "coarsen the spacing or raise the limit");
  o.maxCells = 3072;
  EXPECT_EQ(limitMessage(cube, *coarse, o), "");
}

TEST(SurfaceSeeds, CountsCellsLeftTooLargeAtTheDepthLimit) {
  const CsgDomain<3> cube(unitCube());
  const auto field = makeConstantField<3>(0.08);
  SurfaceSamplingOptions o;
  EXPECT_EQ(sampleSurfaces(cube, *field, 1.0, {}, o).unresolvedCells, 0u);
  o.maxDepth = 6;  // 8 x 8 cells of diagonal 0.18 > g on each face
  const SurfaceSeeds s = sampleSurfaces(cube, *field, 1.0, {}, o);
  EXPECT_EQ(s.unresolvedCells, 6u * 64u);
  EXPECT_EQ(s.cells, 6u * 64u);
}

TEST(SurfaceSeeds, RefusesBadArguments) {
  const CsgDomain<3> cube(unitCube());
  const auto field = makeConstantField<3>(0.1);
  EXPECT_THROW(sampleSurfaces(cube, *field, 1.0, FixedSeeds<3>{{Vec<3>{}}, {}}, {}), std::invalid_argument);
  EXPECT_THROW(sampleSurfaces(cube, *field, 0.0, {}, {}), std::invalid_argument);
  SurfaceSamplingOptions o;
  o.creaseRefinement = 0.5;
  EXPECT_THROW(sampleSurfaces(cube, *field, 1.0, {}, o), std::invalid_argument);
  o = {};
  o.relativeTolerance = 0;
  EXPECT_THROW(sampleSurfaces(cube, *field, 1.0, {}, o), std::invalid_argument);
}

}  // namespace
}  // namespace wellspaced
