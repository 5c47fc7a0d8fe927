/// @file certificate.cpp
/// @brief The certificate of a seed set: spacing ratio and coverage through a kd-tree, the
///        Delaunay quality of interior tets, the paper's bounds, and its text, JSON and SVG forms.
#include "wellspaced/certificate.h"

#include <fmt/format.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "kd_tree.h"
#include "sampling.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/random.h"
#include "wellspaced/svg_chart.h"

namespace wellspaced {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Pairs up to this ratio are examined, so the spacing ratio is exact whenever it is below it
/// (a pair farther apart than twice max(g(p), g(q)) has a ratio above 2).
constexpr double kExactRatioBelow = 2;

/// Nearest-rank percentile of sorted values (0 for none).
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  const std::size_t rank = std::size_t(std::ceil(p / 100 * double(sorted.size())));
  return sorted[std::max<std::size_t>(rank, 1) - 1];
}

/// The largest number of distinct neighbours of a vertex over the mesh's tets.
int maxVertexDegree(const TetMesh& mesh) {
  const std::size_t n = mesh.vertices.size();
  std::vector<std::size_t> start(n + 1, 0);
  for (const auto& t : mesh.tets)
    for (int v : t) ++start[v + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<int> tetsAt(start[n]);
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (int v : mesh.tets[t]) tetsAt[fill[v]++] = int(t);
  tbb::combinable<int> most([] { return 0; });
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t v) {
    std::vector<int> around;
    for (std::size_t k = start[v]; k < start[v + 1]; ++k)
      for (int w : mesh.tets[tetsAt[k]])
        if (w != int(v)) around.push_back(w);
    std::sort(around.begin(), around.end());
    const int degree = int(std::unique(around.begin(), around.end()) - around.begin());
    most.local() = std::max(most.local(), degree);
  });
  return most.combine([](int a, int b) { return std::max(a, b); });
}

/// The smallest (ratio, i, j), i < j: a total order, so ties resolve the same for any threads.
struct ClosestPair {
  double ratio = kInfinity;
  int i = -1, j = -1;
  bool operator<(const ClosestPair& o) const {
    return ratio != o.ratio ? ratio < o.ratio : i != o.i ? i < o.i : j < o.j;
  }
};

void lowerTo(std::atomic<double>& value, double candidate) {
  double current = value.load(std::memory_order_relaxed);
  while (candidate < current && !value.compare_exchange_weak(current, candidate, std::memory_order_relaxed)) {
  }
}

/// Spacing: the smallest ratio (exact below kExactRatioBelow) and the points in conflict. Each
/// point searches the ball of radius min(2, best so far) * g(p), which holds every pair that can
/// still lower the minimum, then (unless a conflict was already met) the ball of radius g(p)
/// until it meets one.
/// Pairs of corners (feature dimension 0) are exempt: both are features of the domain, kept even
/// when closer than g (they are counted in closeCornerPairs).
void measureSpacing(const KdTree& tree, const std::vector<Point3>& points, const std::vector<double>& g,
                    const std::vector<std::uint8_t>& featureDimension, Certificate& c) {
  auto corner = [&](std::size_t i) { return !featureDimension.empty() && featureDimension[i] == 0; };
  std::atomic<double> best{kExactRatioBelow};
  tbb::combinable<ClosestPair> closest;
  std::atomic<std::uint64_t> conflicting{0}, closeCorners{0};
  tbb::parallel_for(std::size_t{0}, points.size(), [&](std::size_t i) {
    bool conflict = false;
    ClosestPair& mine = closest.local();
    if (corner(i))
      tree.forEachWithin(points[i], g[i], [&](int j, double d) {
        if (j > int(i) && corner(j) && d < std::min(g[i], g[j])) ++closeCorners;
        return true;
      });
    tree.forEachWithin(points[i], best.load(std::memory_order_relaxed) * g[i], [&](int j, double d) {
      if (j == int(i) || (corner(i) && corner(j))) return true;
      const double ratio = d / std::min(g[i], g[j]);
      conflict = conflict || ratio < 1;
      if (ratio >= kExactRatioBelow) return true;
      const ClosestPair pair{ratio, std::min(int(i), j), std::max(int(i), j)};
      if (pair < mine) mine = pair;
      lowerTo(best, ratio);
      return true;
    });
    if (!conflict)
      tree.forEachWithin(points[i], g[i], [&](int j, double d) {
        conflict = j != int(i) && !(corner(i) && corner(j)) && d < std::min(g[i], g[j]);
        return !conflict;
      });
    if (conflict) ++conflicting;
  });
  c.closeCornerPairs = closeCorners;
  const ClosestPair pair = closest.combine([](const ClosestPair& a, const ClosestPair& b) { return b < a ? b : a; });
  c.spacingRatio = std::min(pair.ratio, kExactRatioBelow);
  c.closestPair = {pair.i, pair.j};
  c.conflictingPoints = conflicting;
}

void measureCoverage(const Scene& scene, const Report& prepared, const KdTree& tree, const std::vector<double>& g,
                     const CertificateOptions& options, Certificate& c) {
  const std::uint64_t wanted = options.probes ? options.probes : std::max<std::uint64_t>(100000, 2 * c.points);
  const std::vector<Point3> probes = coverageProbes(scene, prepared, wanted, options);
  c.probes = probes.size();
  std::vector<double> ratio(probes.size());
  std::atomic<std::uint64_t> addable{0};
  tbb::parallel_for(std::size_t{0}, probes.size(), [&](std::size_t k) {
    const double gx = spacingAt(scene, prepared, probes[k]);
    ratio[k] = tree.nearest(probes[k]).second / gx;
    // x could be added to the set when no point p has ||x - p|| < min(g(x), g(p)).
    bool conflict = false;
    tree.forEachWithin(probes[k], gx, [&](int j, double d) {
      conflict = d < std::min(gx, g[j]);
      return !conflict;
    });
    if (!conflict) ++addable;
  });
  c.addableProbes = addable;
  c.coverage = 0;
  for (std::size_t k = 0; k < probes.size(); ++k)
    if (ratio[k] > c.coverage) {
      c.coverage = ratio[k];
      c.worstProbe = probes[k];
    }
}

/// @throw InputError for a 2D scene
void requireThreeDimensions(const Scene& scene) {
  if (scene.dimension != 3)
    throw InputError(scene.file + ": /dimension: the certificate exists for dimension 3 only so far");
}

/// Radical inverse of i in base b: the digits of i mirrored behind the point.
double radicalInverse(std::uint64_t i, unsigned base) {
  double result = 0, scale = 1.0 / base;
  for (; i; i /= base, scale /= base) result += double(i % base) * scale;
  return result;
}

}  // namespace

DelaunayQuality delaunayQuality(const TetMesh& delaunay, const CsgDomain<3>& domain, double sliverDegrees) {
  DelaunayQuality q;
  q.tets = delaunay.tets.size();
  q.sliverDegrees = sliverDegrees;
  const std::size_t n = delaunay.tets.size();
  std::vector<double> radiusEdge(n), minDihedral(n);
  // Per tet: bit 0 circumball inside, bit 1 circumcenter inside, bit 2 centroid inside.
  std::vector<char> where(n);
  std::vector<double> depth(n, -kInfinity);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t t) {
    const auto& v = delaunay.tets[t];
    const Point3 &a = delaunay.vertices[v[0]], &b = delaunay.vertices[v[1]], &c = delaunay.vertices[v[2]],
                 &d = delaunay.vertices[v[3]];
    const Circumsphere s = circumsphere(a, b, c, d);
    Vec<3> centroid;
    for (int k = 0; k < 3; ++k) centroid[k] = 0.25 * (a[k] + b[k] + c[k] + d[k]);
    const bool finite = std::isfinite(s.radius);
    const double centerBound = finite ? domain.signedBound(Vec<3>{s.center}) : kInfinity;
    where[t] = char((finite && -centerBound >= s.radius) | (centerBound <= 0) << 1 | domain.contains(centroid) << 2);
    if (finite) depth[t] = centerBound / s.radius;
    if (!(where[t] & 3)) return;
    radiusEdge[t] = s.radius / shortestEdge(a, b, c, d);
    minDihedral[t] = minDihedralDegrees(a, b, c, d);
  });
  std::vector<double> centerInside;
  std::size_t worst = n;
  for (std::size_t t = 0; t < n; ++t) {
    if (where[t] & 1) {
      if (worst == n || radiusEdge[t] > radiusEdge[worst]) worst = t;
      q.radiusEdge.push_back(radiusEdge[t]);
      q.minDihedral.push_back(minDihedral[t]);
      q.slivers += minDihedral[t] < sliverDegrees;
    }
    if (where[t] & 2) centerInside.push_back(radiusEdge[t]);
    if (where[t] & 4) {
      ++q.domainTets;
      q.outsideCenterTets += !(where[t] & 2);
    }
    q.maxOutsideDepth = std::max(q.maxOutsideDepth, depth[t]);
  }
  if (worst < n) {
    const auto& v = delaunay.tets[worst];
    const Point3 &a = delaunay.vertices[v[0]], &b = delaunay.vertices[v[1]], &c = delaunay.vertices[v[2]],
                 &d = delaunay.vertices[v[3]];
    const Circumsphere s = circumsphere(a, b, c, d);
    q.worstTet = {{std::uint32_t(v[0]), std::uint32_t(v[1]), std::uint32_t(v[2]), std::uint32_t(v[3])},
                  Point3{s.center[0], s.center[1], s.center[2]}, s.radius, shortestEdge(a, b, c, d)};
  }
  q.centerInsideTets = centerInside.size();
  tbb::parallel_sort(centerInside.begin(), centerInside.end());
  q.centerInsideRadiusEdgeP99 = percentile(centerInside, 99);
  q.centerInsideRadiusEdgeMax = centerInside.empty() ? 0 : centerInside.back();
  q.interiorTets = q.radiusEdge.size();
  std::vector<double> sorted = q.radiusEdge;
  tbb::parallel_sort(sorted.begin(), sorted.end());
  q.radiusEdgeMedian = percentile(sorted, 50);
  q.radiusEdgeP99 = percentile(sorted, 99);
  q.radiusEdgeMax = sorted.empty() ? 0 : sorted.back();
  sorted = q.minDihedral;
  tbb::parallel_sort(sorted.begin(), sorted.end());
  q.dihedralMin = sorted.empty() ? 0 : sorted.front();
  q.dihedralP1 = percentile(sorted, 1);
  q.maxDegree = maxVertexDegree(restrictToDomain(delaunay, domain, KeepRule::Circumcenter));
  return q;
}

std::vector<Point3> coverageProbes(const Scene& scene, const Report& prepared, std::uint64_t count,
                                   const CertificateOptions& options) {
  requireThreeDimensions(scene);
  const CsgDomain<3>& domain = *scene.geometry3.domain;
  const AABB<3> box = domain.bounds();
  if (box.empty()) return {};
  double shift[3];
  for (int k = 0; k < 3; ++k) shift[k] = unitInterval(mix64(mix64(options.probeSeed) + k));
  const unsigned bases[3] = {2, 3, 5};
  auto candidate = [&](std::uint64_t i) {
    Point3 x;
    for (int k = 0; k < 3; ++k) {
      const double u = radicalInverse(i + 1, bases[k]) + shift[k];
      x[k] = box.lo[k] + (u - std::floor(u)) * (box.hi[k] - box.lo[k]);
    }
    return x;
  };
  auto isProbe = [&](const Point3& x) {
    const double s = domain.signedBound(Vec<3>{x});
    if (options.coverage == CoverageRegion::Everywhere) return s <= 0;
    return -s >= options.interiorMargin * spacingAt(scene, prepared, x);
  };
  return firstAccepted(count, 64 * count + 1000000, candidate, isProbe);
}

Certificate certify(const Scene& scene, const Report& prepared, const std::vector<Point3>& points,
                    const CertificateOptions& options, const std::vector<std::uint8_t>& featureDimension) {
  requireThreeDimensions(scene);
  if (!featureDimension.empty() && featureDimension.size() != points.size())
    throw InputError(fmt::format("certify: {} points but {} feature dimensions", points.size(), featureDimension.size()));
  const double boundaryRatio = scene.generator.boundaryRatio;
  const CsgDomain<3>& domain = *scene.geometry3.domain;
  const double boundaryTolerance = 1e-9 * domain.bounds().maxExtent();
  auto progress = [&](const char* phase, double f) {
    if (options.progress) options.progress(phase, f);
  };
  Certificate c;
  c.points = points.size();
  c.alphaG = prepared.scale * prepared.lipschitz;
  c.delta = 2 + c.alphaG;
  c.coverageRegion = options.coverage;
  c.interiorMargin = options.interiorMargin;
  c.theorem4Bound = c.alphaG < 1 ? 1 / (1 - c.alphaG) : kInfinity;
  c.lemma7Bound = c.alphaG * c.delta < 1 ? c.delta / (1 - c.alphaG * c.delta) : kInfinity;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    auto t0 = Clock::now();
    progress("spacing", 0);
    std::vector<double> g(points.size());
    std::atomic<std::uint64_t> outside{0};
    tbb::parallel_for(std::size_t{0}, points.size(), [&](std::size_t i) {
      g[i] = spacingAt(scene, prepared, points[i]);
      if (!featureDimension.empty() && featureDimension[i] < 3) g[i] /= boundaryRatio;
      // Boundary seeds are on the boundary up to the rounding of their construction (a point
      // projected onto a sphere can land 1e-17 outside it): they are inside within 1e-9 relative.
      const bool onBoundary = !featureDimension.empty() && featureDimension[i] < 3;
      if (domain.signedBound(Vec<3>{points[i]}) > (onBoundary ? boundaryTolerance : 0)) ++outside;
    });
    c.outside = outside;
    const KdTree tree(points);
    measureSpacing(tree, points, g, featureDimension, c);
    c.secondsSpacing = secondsSince(t0);
    t0 = Clock::now();
    progress("coverage", 0);
    measureCoverage(scene, prepared, tree, g, options, c);
    c.secondsCoverage = secondsSince(t0);
    t0 = Clock::now();
    progress("delaunay", 0);
    const TetMesh dt = delaunayTetrahedralize(points, options.threads);
    c.secondsDelaunay = secondsSince(t0);
    t0 = Clock::now();
    progress("quality", 0);
    c.quality = delaunayQuality(dt, domain, options.sliverDegrees);
    c.secondsQuality = secondsSince(t0);
    progress("quality", 1);
  });
  c.maximal = c.addableProbes == 0 && c.quality.radiusEdgeMax <= c.theorem4Bound;
  c.insideOk = c.outside == 0;
  c.spacingOk = c.conflictingPoints == 0;
  c.coverageOk = c.coverage <= c.delta;
  c.radiusEdgeOk = c.quality.radiusEdgeMax <= c.lemma7Bound;
  c.passed = c.insideOk && c.spacingOk && c.coverageOk && c.radiusEdgeOk;
  return c;
}

std::string certificateToText(const Certificate& c, const std::string& seedsName) {
  auto status = [](bool ok) { return ok ? "ok  " : "FAIL"; };
  const DelaunayQuality& q = c.quality;
  const char* pad = "                     ";  // continuation lines, under the values
  std::string s = fmt::format("certificate of {}: {} points; g has alpha_g {:.4g}, delta = 2 + alpha_g = {:.4g}\n",
                              seedsName, c.points, c.alphaG, c.delta);
  s += fmt::format("  inside       {}  {} points outside the domain\n", status(c.insideOk), c.outside);
  const std::string ratio = c.closestPair[0] >= 0 ? fmt::format("{:.8g}", c.spacingRatio) : ">= 2";
  s += fmt::format("  spacing      {}  ratio {} (min |p-q| / min(g(p), g(q)), needs >= 1); {} points in conflict\n",
                   status(c.spacingOk), ratio, c.conflictingPoints);
  if (c.closeCornerPairs)
    s += fmt::format("{}{} pairs of corners closer than g (features of the domain, exempt): the domain's "
                     "feature size is below the spacing there\n",
                     pad, c.closeCornerPairs);
  s += fmt::format("  coverage     {}  delta {:.6g} (max dist(x, S) / g(x) over {} probes, needs <= {:.4g})\n",
                   status(c.coverageOk), c.coverage, c.probes, c.delta);
  if (c.coverageRegion == CoverageRegion::Interior)
    s += fmt::format("{}probes in the interior only (>= {:g} g(x) from the boundary)\n", pad, c.interiorMargin);
  else
    s += fmt::format("{}probes everywhere in the domain\n", pad);
  s += fmt::format("{}worst probe ({:.6g}, {:.6g}, {:.6g}); {} probes could be added to the set\n", pad,
                   c.worstProbe[0], c.worstProbe[1], c.worstProbe[2], c.addableProbes);
  s += fmt::format("  radius-edge  {}  median {:.4g}, p99 {:.4g}, max {:.4g} over {} interior tets (needs <= {:.4g})\n",
                   status(c.radiusEdgeOk), q.radiusEdgeMedian, q.radiusEdgeP99, q.radiusEdgeMax, q.interiorTets,
                   c.lemma7Bound);
  s += fmt::format("{}Theorem 4 (maximal sets): 1 / (1 - alpha_g) = {:.4g}{}\n", pad, c.theorem4Bound,
                   c.maximal ? "   <- applies: the set is maximal as far as measured" : "");
  s += fmt::format("{}Lemma 7 (delta-samples): delta / (1 - alpha_g delta) = {:.4g}{}\n", pad, c.lemma7Bound,
                   c.maximal ? "" : "   <- applies: the set is not maximal");
  s += fmt::format(
      "  dihedral           smallest {:.3g} deg, p1 {:.3g} deg (of each interior tet's smallest angle); "
      "{} slivers (< {:g} deg)\n",
      q.dihedralMin, q.dihedralP1, q.slivers, q.sliverDegrees);
  s += fmt::format("  delaunay           {} tets, {} interior (circumball inside the domain); max vertex degree {}\n",
                   q.tets, q.interiorTets, q.maxDegree);
  s += fmt::format("  boundary           {} tets with circumcenter in the domain: radius-edge p99 {:.4g}, max {:.4g}\n",
                   q.centerInsideTets, q.centerInsideRadiusEdgeP99, q.centerInsideRadiusEdgeMax);
  s += fmt::format("{}{} of {} tets with centroid in the domain ({:.2f}%) have their circumcenter outside it; "
                   "deepest outside: {:.3g} circumradii\n",
                   pad, q.outsideCenterTets, q.domainTets,
                   q.domainTets ? 100.0 * double(q.outsideCenterTets) / double(q.domainTets) : 0.0,
                   std::max(q.maxOutsideDepth, 0.0));
  s += fmt::format("  seconds            spacing {:.2f}, coverage {:.2f}, delaunay {:.2f}, quality {:.2f}\n",
                   c.secondsSpacing, c.secondsCoverage, c.secondsDelaunay, c.secondsQuality);
  s += fmt::format("verdict: {}\n", c.passed ? "PASS" : "FAIL");
  return s;
}

std::string certificateToJson(const Certificate& c) {
  const DelaunayQuality& q = c.quality;
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::ordered_json j;
  j["points"] = c.points;
  j["alpha_g"] = c.alphaG;
  j["delta"] = c.delta;
  j["inside"] = {{"outside", c.outside}, {"ok", c.insideOk}};
  j["spacing"] = {{"ratio", number(c.spacingRatio)},
                  {"closest_pair", c.closestPair},
                  {"conflicting_points", c.conflictingPoints},
                  {"close_corner_pairs", c.closeCornerPairs},
                  {"ok", c.spacingOk}};
  j["coverage"] = {{"delta", number(c.coverage)},
                   {"region", c.coverageRegion == CoverageRegion::Interior ? "interior" : "everywhere"},
                   {"interior_margin", c.interiorMargin},
                   {"probes", c.probes},
                   {"worst_probe", c.worstProbe},
                   {"addable_probes", c.addableProbes},
                   {"ok", c.coverageOk}};
  j["delaunay"] = {
      {"tets", q.tets},
      {"interior_tets", q.interiorTets},
      {"radius_edge", {{"median", q.radiusEdgeMedian}, {"p99", q.radiusEdgeP99}, {"max", q.radiusEdgeMax}}},
      {"worst_tet",
       {{"vertices", q.worstTet.vertices},
        {"circumcenter", q.worstTet.circumcenter},
        {"circumradius", q.worstTet.circumradius},
        {"shortest_edge", q.worstTet.shortestEdge}}},
      {"dihedral_degrees", {{"min", q.dihedralMin}, {"p1", q.dihedralP1}}},
      {"slivers", q.slivers},
      {"sliver_degrees", q.sliverDegrees},
      {"max_degree", q.maxDegree},
      {"center_inside_tets", q.centerInsideTets},
      {"center_inside_radius_edge", {{"p99", q.centerInsideRadiusEdgeP99}, {"max", q.centerInsideRadiusEdgeMax}}},
      {"domain_tets", q.domainTets},
      {"outside_center_tets", q.outsideCenterTets},
      {"outside_center_share", q.domainTets ? double(q.outsideCenterTets) / double(q.domainTets) : 0.0},
      {"max_outside_depth", std::max(q.maxOutsideDepth, 0.0)}};
  j["bounds"] = {{"theorem4", number(c.theorem4Bound)},
                 {"lemma7", number(c.lemma7Bound)},
                 {"maximal", c.maximal},
                 {"applies", c.maximal ? "theorem4" : "lemma7"},
                 {"radius_edge_ok", c.radiusEdgeOk}};
  j["seconds"] = {{"spacing", c.secondsSpacing},
                  {"coverage", c.secondsCoverage},
                  {"delaunay", c.secondsDelaunay},
                  {"quality", c.secondsQuality}};
  j["passed"] = c.passed;
  return j.dump(2) + "\n";
}

std::string certificateFailures(const Certificate& c) {
  std::vector<std::string> failed;
  if (!c.insideOk) failed.push_back(fmt::format("inside: {} points outside the domain", c.outside));
  if (!c.spacingOk)
    failed.push_back(
        fmt::format("spacing: {} points in conflict (ratio {:.4g} < 1)", c.conflictingPoints, c.spacingRatio));
  if (!c.coverageOk)
    failed.push_back(fmt::format("coverage: delta {:.4g} > {:.4g} at ({:.6g}, {:.6g}, {:.6g})", c.coverage, c.delta,
                                 c.worstProbe[0], c.worstProbe[1], c.worstProbe[2]));
  if (!c.radiusEdgeOk)
    failed.push_back(
        fmt::format("radius-edge: max {:.4g} > Lemma 7's bound {:.4g}", c.quality.radiusEdgeMax, c.lemma7Bound));
  std::string s;
  for (const auto& f : failed) s += (s.empty() ? "" : "; ") + f;
  return s;
}

std::string qualityPlotSvg(const Certificate& seeds, const DelaunayQuality& baseline, const std::string& title) {
  // Radius-edge: log-spaced bins from 0.5 to 100 (values beyond fall in the last bin); smallest
  // dihedral angle: 1.5-degree bins up to 72 (the regular tet's 70.5 is the largest possible).
  constexpr int kBins = 48;
  auto histogram = [&](const std::vector<double>& values, const std::vector<double>& edges) {
    std::vector<double> share(edges.size() - 1, 0);
    for (double v : values) {
      const auto at = std::upper_bound(edges.begin(), edges.end(), v) - edges.begin() - 1;
      share[std::clamp<std::ptrdiff_t>(at, 0, kBins - 1)] += 100.0 / double(values.size());
    }
    return share;
  };
  std::vector<double> ratioEdges(kBins + 1), angleEdges(kBins + 1);
  for (int i = 0; i <= kBins; ++i) {
    ratioEdges[i] = 0.5 * std::pow(200.0, double(i) / kBins);
    angleEdges[i] = 1.5 * i;
  }
  Chart ratio, angle;
  ratio.title = "radius-edge ratio of interior tets";
  ratio.xLabel = "circumradius / shortest edge";
  ratio.logX = true;
  angle.title = "smallest dihedral angle of interior tets";
  angle.xLabel = "degrees";
  ratio.yLabel = angle.yLabel = "% of interior tets";
  const struct {
    const DelaunayQuality& q;
    const char* name;
    const char* color;
  } sets[] = {{seeds.quality, "seeds", "#1f77b4"}, {baseline, "Poisson, same count", "#d62728"}};
  for (const auto& set : sets) {
    const DelaunayQuality& q = set.q;
    ratio.series.push_back({fmt::format("{} (max {:.3g})", set.name, q.radiusEdgeMax), set.color, ratioEdges,
                            histogram(q.radiusEdge, ratioEdges), true, false});
    angle.series.push_back({fmt::format("{} ({} slivers)", set.name, q.slivers), set.color, angleEdges,
                            histogram(q.minDihedral, angleEdges), true, false});
  }
  if (std::isfinite(seeds.theorem4Bound))
    ratio.markers.push_back({seeds.theorem4Bound, fmt::format("Theorem 4: {:.3g}", seeds.theorem4Bound), "#555"});
  if (std::isfinite(seeds.lemma7Bound))
    ratio.markers.push_back({seeds.lemma7Bound, fmt::format("Lemma 7: {:.3g}", seeds.lemma7Bound), "#555"});
  angle.markers.push_back(
      {seeds.quality.sliverDegrees, fmt::format("sliver: {:g} deg", seeds.quality.sliverDegrees), "#555"});
  return chartsSvg({ratio, angle}, title);
}

}  // namespace wellspaced
