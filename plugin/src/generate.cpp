#include <tbb/enumerable_thread_specific.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <sstream>

#include "boundary_pass.h"
#include "seed_writer.h"
#include "wellspaced/csg/voxelize.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/huge_pages.h"
#include "wellspaced/generator/point_limit.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The default resolution: the boundary terms' resolution (size / grading, see
/// SpacingField::boundaryResolution) over 2.5, so that the grid's distance error (a few hundredths
/// of a voxel at faces, up to about half a voxel where closest points jump) moves a term by at
/// most a fifth of its size, and near the surface, where the terms are largest, by far less ...
constexpr double kVoxelsPerBoundaryResolution = 2.5;
/// ... and no coarser than this many voxels across the domain's largest extent, so that its
/// shape stays resolved when the gradings are small.
constexpr double kLeastVoxelsAcrossDomain = 64;

/// The grids the formula needs, bound to it. @param alongside as voxelizeDomain's (empty: none);
/// it runs only when the formula has a `boundary` term. @return the boundary distance grid, or
/// null without a `boundary` term
template <int D>
std::shared_ptr<const BoundaryDistance<3>> prepareGrid(Scene& scene, SceneGeometry<D>& geometry,
                                                      const GenerateOptions& options, Report& report,
                                                      const std::function<void()>& alongside) {
  SpacingField<D>& field = *geometry.spacing;
  std::shared_ptr<const BoundaryDistance<3>> grid;
  if (!field.usesBoundary() && !field.usesFeatureSize()) return grid;
  if constexpr (D == 2) {
    throw InputError(scene.file + ": /spacing: the boundary feature needs the distance grid, which exists for "
                     "dimension 3 only so far");
  } else {
    const AABB<3> box = geometry.domain->bounds();
    // The band must reach as far as a boundary or feature_size term can be the smallest one;
    // beyond it the grids read clamped values, which change no value of the formula.
    const double reach = std::min(field.boundaryReach(box, std::numeric_limits<double>::infinity()),
                                  2 * box.halfDiagonal());
    if (options.progress) options.progress("grid", 0);
    // One voxel size for both grids: the finer of the two defaults (see voxelize.h for the
    // feature size's, which measures the domain's thinnest part in a coarse first pass).
    double voxel = std::numeric_limits<double>::infinity();
    if (scene.grid.voxelSize) voxel = *scene.grid.voxelSize;
    if (!scene.grid.voxelSize && field.usesBoundary())
      voxel = std::min(field.boundaryResolution(1) / kVoxelsPerBoundaryResolution,
                       box.maxExtent() / kLeastVoxelsAcrossDomain);
    if (!scene.grid.voxelSize && field.usesFeatureSize())
      voxel = std::min(voxel, defaultFeatureSizeVoxelSize(*geometry.domain, field.featureSizeFloor(), reach,
                                                          options.maxVoxels));
    if (field.usesBoundary()) {
      VoxelizeOptions vo;
      vo.voxelSize = voxel;
      vo.bandWidth = reach + 2 * voxel;
      // Outside, the formula is read only by the trilinear stencils of points in the domain and
      // on its boundary, within a voxel of it: the least band (a third of the work at 8 voxels).
      vo.exteriorBandWidth = voxel;
      vo.maxVoxels = options.maxVoxels;
      VoxelizeStats stats;
      grid = voxelizeDomain(*geometry.domain, vo, &stats, alongside);
      field.bindBoundary(grid);
      report.voxelSize = stats.voxelSize;
      report.bandWidth = stats.bandWidth;
      report.exteriorBandWidth = stats.exteriorBandWidth;
      report.gridMethod = voxelizeMethodName(stats.method);
      report.gridVoxels = stats.activeVoxels;
      report.gridBytes = stats.memoryBytes;
    }
    if (field.usesFeatureSize()) {
      FeatureSizeOptions fo;
      fo.voxelSize = voxel;
      fo.reach = reach + 2 * voxel;
      fo.maxVoxels = options.maxVoxels;
      FeatureSizeStats stats;
      field.bindFeatureSize(estimateFeatureSize(*geometry.domain, fo, &stats));
      report.voxelSize = stats.voxelSize;
      report.bandWidth = std::max(report.bandWidth, stats.reach);
      // The lattice's closest points come from a mesh.
      if (report.gridMethod.empty()) report.gridMethod = voxelizeMethodName(VoxelizeMethod::Mesh);
      report.gridVoxels += stats.storedPoints;
      report.gridBytes += stats.memoryBytes;
    }
  }
  return grid;
}

/// What alpha and the scale mean for one plummer term (see PlummerTermReport).
template <int D>
PlummerTermReport plummerTermReport(const PlummerTerm& term, const AABB<D>& domainBox, const Report& report) {
  PlummerTermReport r;
  r.path = term.path;
  Vec<D> center;
  for (int i = 0; i < D; ++i) center[i] = term.center[i];
  r.reach = domainBox.farthestDistanceTo(center);
  r.radiusBeta = plummerRadiusOfSlope(report.beta / term.factor, term.stars, term.scale);
  r.slopeAtReach = term.factor * plummerSpacingDerivative(r.reach, term.stars, term.scale);
  char text[400];
  if (r.reach <= r.radiusBeta) {
    r.action = "within";
    std::snprintf(text, sizeof text,
                  "the domain stays within r = %.4g of the center, inside the radius r_beta = %.4g where ls' = beta: "
                  "the term's slope is at most %.4g there",
                  r.reach, r.radiusBeta, r.slopeAtReach);
  } else if (report.scale == 1) {
    r.action = "capped";
    std::snprintf(text, sizeof text,
                  "the domain reaches r = %.4g beyond the radius r_beta = %.4g where ls' = beta (slope %.4g at r = %.4g), "
                  "but alpha over the domain is %.4g < beta: the term is capped by the other terms of its min where it "
                  "is steep; g not scaled",
                  r.reach, r.radiusBeta, r.slopeAtReach, r.reach, report.lipschitz);
  } else {
    r.action = "scaled";
    std::snprintf(text, sizeof text,
                  "the domain reaches r = %.4g beyond the radius r_beta = %.4g where ls' = beta (slope %.4g at r = %.4g); "
                  "alpha over the domain is %.4g >= beta, so g was scaled by beta/alpha = %.4g",
                  r.reach, r.radiusBeta, r.slopeAtReach, r.reach, report.lipschitz, report.scale);
  }
  r.summary = text;
  return r;
}

/// The generation's random seed: the option's, else the scene's.
std::uint64_t generationSeed(const Scene& scene, const GenerateOptions& options) {
  return options.seed ? *options.seed : scene.generator.seed;
}

/// The grids, alpha and the scale. @param alongside as prepareGrid's
/// @param[out] grid optional: prepareGrid's result
template <int D>
Report prepareIn(Scene& scene, SceneGeometry<D>& geometry, const GenerateOptions& options,
                 const std::function<void()>& alongside = {},
                 std::shared_ptr<const BoundaryDistance<3>>* grid = nullptr) {
  Report report;
  report.seed = generationSeed(scene, options);
  report.threads = options.threads;
  report.gapFilling = scene.generator.gapFilling;
  report.beta = scene.generator.beta;
  const SpacingField<D>& field = *geometry.spacing;
  report.formula = field.describe();

  auto t0 = std::chrono::steady_clock::now();
  std::shared_ptr<const BoundaryDistance<3>> boundaryGrid = prepareGrid(scene, geometry, options, report, alongside);
  if (grid) *grid = std::move(boundaryGrid);
  report.secondsGrid = secondsSince(t0);

  t0 = std::chrono::steady_clock::now();
  if (options.progress) options.progress("lipschitz", 0);
  const LipschitzBound alpha = boundLipschitz(field, geometry.domain->bounds());
  report.lipschitz = alpha.alpha;
  report.lipschitzMethod = alpha.method;
  report.secondsLipschitz = secondsSince(t0);
  if (alpha.alpha >= scene.generator.beta) {
    if (scene.generator.lipschitz == LipschitzMode::Error) {
      std::ostringstream m;
      m << scene.file << ": /generator/lipschitz: the formula's Lipschitz constant " << alpha.alpha
        << " is at least beta " << scene.generator.beta << " and lipschitz is \"error\" (use \"scale\" to apply g = (beta/alpha) * spacing)";
      throw InputError(m.str());
    }
    report.scale = scene.generator.beta / alpha.alpha;
  }
  report.delta = 2 + report.scale * report.lipschitz;
  // Lemma 7 for the tets whose circumcenter c is in the domain: the empty ball has R <= delta g(c)
  // (coverage holds up to the boundary), an edge is >= min g_b of its ends >= (g(c) - alpha_g R) / c_b.
  const double alphaG = report.scale * report.lipschitz;
  const double boundaryRatio = scene.generator.conform && D == 3 ? scene.generator.boundaryRatio : 1.0;
  report.radiusEdgeBound = alphaG * report.delta < 1 ? boundaryRatio * report.delta / (1 - alphaG * report.delta)
                                                     : std::numeric_limits<double>::infinity();
  report.usesFeatureSize = field.usesFeatureSize();
  report.featureSizeNote =
      report.usesFeatureSize
          ? "the formula has a feature_size term: the spacing follows the domain's local feature size"
          : "the formula ignores the domain's feature size (no feature_size term): thin parts of the domain get "
            "only the points the formula's own terms ask for";
  for (const PlummerTerm& term : scene.plummerTerms)
    report.plummer.push_back(plummerTermReport<D>(term, geometry.domain->bounds(), report));
  return report;
}

/// What the interior filter starts from: the report so far, its options and the boundary seeds.
template <int D>
struct Generation {
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  Report report;
  PointGenerationOptions options;
  FixedSeeds<D> fixed;
  std::vector<std::uint8_t> fixedDimension;       ///< of each fixed seed (SeedSet::featureDimension)
  std::vector<std::array<int, 3>> fixedSurfaces;  ///< of each fixed seed (SeedSet::surfaces)

  /// Seed `index` of the generation (the fixed seeds lead) with its feature columns, as
  /// writeSeeds writes a SeedSet of generate() (2D seeds have z = 0).
  void putRow(char* row, std::size_t index, const SpacedPoint<D>& seed) const {
    putSeedPlyRow(row, point3(seed.x), seed.g, true, dimensionOf(index), surfacesOf(index));
  }
  std::uint8_t dimensionOf(std::size_t index) const {
    return index < fixedDimension.size() ? fixedDimension[index] : 3;
  }
  std::array<int, 3> surfacesOf(std::size_t index) const {
    return index < fixedSurfaces.size() ? fixedSurfaces[index] : std::array<int, 3>{-1, -1, -1};
  }
  static std::array<double, 3> point3(const Vec<D>& x) {
    std::array<double, 3> p{0, 0, 0};
    for (int k = 0; k < D; ++k) p[k] = x[k];
    return p;
  }
};

/// The boundary pass at one scale: its seeds and what the report says of it.
struct BoundaryPass {
  double scale = 0;  ///< g_b = scale / ratio * the formula; 0 before the pass ran
  BoundaryReport report;
  BoundarySeeds seeds;

  /// The pass reads the formula's `boundary` terms through distanceOnTheBoundary(); they are
  /// bound to `distance` (the grid, or null before it) after it.
  void run(const SceneGeometry<3>& geometry, SpacingField<3>& field, double passScale, std::uint64_t seed,
           double ratio, const GenerateOptions& options, const std::shared_ptr<const BoundaryDistance<3>>& distance) {
    if (options.progress) options.progress("boundary", 0);
    report = {};
    report.ratio = ratio;
    field.bindBoundary(distanceOnTheBoundary());
    seeds = placeBoundarySeeds(*geometry.domain, field, passScale / ratio, seed, options.threads, report);
    field.bindBoundary(distance);
    report.conform = true;
    scale = passScale;
    if (options.progress) options.progress("boundary", 1);
  }
};

/// Everything before the interior filter: the spacing, the point limit, the boundary pass (3D),
/// whose seeds lead the result and repel the interior candidates.
template <int D>
Generation<D> prepareGeneration(Scene& scene, SceneGeometry<D>& geometry, const GenerateOptions& options) {
  Generation<D> g;
  SpacingField<D>& field = *geometry.spacing;
  const std::uint64_t seed = generationSeed(scene, options);
  const double ratio = scene.generator.boundaryRatio;
  const bool conform = D == 3 && scene.generator.conform;
  BoundaryPass pass;
  // The boundary pass reads the formula at points of the boundary only, where it needs no grid
  // (distanceOnTheBoundary), so it runs while the grid is made, with scale 1: the scale unless
  // alpha >= beta, which the grid tells (then it runs again). The point limit is checked before
  // it without the grid: soundly, an unbound `boundary` term counting as no smaller than the
  // others allow, and scale <= 1; the generator checks again with the grid before its work.
  std::function<void()> alongside;
  if constexpr (D == 3) {
    if (conform && field.usesBoundary() && !field.usesFeatureSize())
      alongside = [&] {
        field.bindBoundary(nullptr);
        refuseAbovePointLimit(*geometry.domain, field, 1.0, options.maxPoints, options.threads);
        pass.run(geometry, field, 1.0, seed, ratio, options, nullptr);
        pass.report.alongsideGrid = true;
      };
  }
  std::shared_ptr<const BoundaryDistance<3>> grid;
  g.report = prepareIn(scene, geometry, options, alongside, &grid);
  Report& report = g.report;
  if constexpr (D == 3) {
    if (conform) {
      if (pass.scale != report.scale) {
        // Before the boundary pass; the generator checks again for its own callers (a cheap cover).
        refuseAbovePointLimit(*geometry.domain, field, report.scale, options.maxPoints, options.threads);
        pass.run(geometry, field, report.scale, seed, ratio, options, grid);
      }
      report.boundary = std::move(pass.report);
      g.fixed = std::move(pass.seeds.seeds);
      g.fixedDimension = std::move(pass.seeds.dimension);
      g.fixedSurfaces = std::move(pass.seeds.surfaces);
    }
  }
  if (!conform) {
    report.boundary.ratio = ratio;
    report.boundary.skipped =
        D == 3 ? "generator.conform is false" : "the boundary pass exists for dimension 3 only";
    refuseAbovePointLimit(*geometry.domain, field, report.scale, options.maxPoints, options.threads);
  }
  PointGenerationOptions& po = g.options;
  po.seed = report.seed;
  po.oversampling = scene.generator.oversampling;
  po.gapFilling = scene.generator.gapFilling;
  po.threads = options.threads;
  po.maxPoints = options.maxPoints;
  po.progress = options.progress;
  return g;
}

/// The filter's statistics into the report. @throw LimitError above the point limit
template <int D>
void reportGeneration(Generation<D>& g, const PointGenerationStats& stats, const GenerateOptions& options) {
  Report& report = g.report;
  report.generation = stats;
  report.boundary.pointsByDimension[3] = stats.points - g.fixed.points.size();
  report.points = stats.points;
  if (report.points > options.maxPoints) {
    throw LimitError("the scene produced " + std::to_string(report.points) + " points, more than the limit " +
                     std::to_string(options.maxPoints));
  }
}

template <int D>
SeedSet generateIn(Scene& scene, SceneGeometry<D>& geometry, const GenerateOptions& options) {
  Generation<D> g = prepareGeneration(scene, geometry, options);
  SeedSet out;
  out.dimension = D;
  const SeedReceiver<D> into = seedVectorsReceiver<D>(out.points, out.spacing);
  const PointGenerationStats stats =
      generateWellSpacedPointsInto(*geometry.domain, *geometry.spacing, g.report.scale, g.options, g.fixed, into);
  reportGeneration(g, stats, options);
  out.featureDimension = std::move(g.fixedDimension);
  out.featureDimension.resize(out.points.size(), 3);
  out.surfaces = std::move(g.fixedSurfaces);
  out.report = std::move(g.report);
  out.report.secondsTotal = secondsSince(g.start);
  return out;
}

template <int D>
Report generateToFileIn(Scene& scene, SceneGeometry<D>& geometry, const GenerateOptions& options,
                        const std::string& path) {
  Generation<D> g = prepareGeneration(scene, geometry, options);
  // With feature columns, as generate() gives every seed set it makes.
  SeedFileWriter writer(path, true);
  std::size_t written = 0;
  double secondsWrite = 0;
  const SeedSink<D> sink = [&](const SpacedPoint<D>* seeds, std::size_t n) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < n; ++i, ++written)
      writer.add(g.point3(seeds[i].x), seeds[i].g, g.dimensionOf(written), g.surfacesOf(written));
    secondsWrite += secondsSince(t0);
  };
  const PointGenerationStats stats = generateWellSpacedPointsStreamed(*geometry.domain, *geometry.spacing,
                                                                      g.report.scale, g.options, g.fixed, sink);
  reportGeneration(g, stats, options);
  const auto t0 = std::chrono::steady_clock::now();
  writer.commit();
  g.report.secondsWrite = secondsWrite + secondsSince(t0);
  g.report.secondsTotal = secondsSince(g.start);
  return std::move(g.report);
}

template <int D>
Report generateToFileInMemoryIn(Scene& scene, SceneGeometry<D>& geometry, const GenerateOptions& options,
                                const std::string& path) {
  if (seedFormatFor(path) != SeedFormat::Ply) {  // text rows have no fixed width: written after
    SeedSet seeds = generateIn<D>(scene, geometry, options);
    const auto t0 = std::chrono::steady_clock::now();
    writeSeeds(seeds, path);
    seeds.report.secondsWrite = secondsSince(t0);
    seeds.report.secondsTotal += seeds.report.secondsWrite;
    return std::move(seeds.report);
  }
  // With feature columns, as generate() gives every seed set it makes; created before the work,
  // so that an unwritable path is refused at once.
  PositionedPlyWriter file(path, true);
  Generation<D> g = prepareGeneration(scene, geometry, options);
  // Each worker's rows, written when the next tile does not follow them or they fill 256 KiB: a
  // worker gets runs of consecutive tiles, and a system call per tile (about 300 seeds) would
  // cost more than the rows. The buffer is reserved once and reused: fresh memory costs a page
  // fault per 4 KiB (measured: 4 MiB batches that grew took 12 ms of the 10^5 cube's 0.11 s).
  struct RowBatch {
    std::uint64_t first = 0;
    std::size_t rows = 0;
    std::vector<char> bytes;
  };
  constexpr std::size_t kBatchBytes = std::size_t{1} << 18;
  tbb::enumerable_thread_specific<RowBatch> batches([] {
    RowBatch b;
    b.bytes.reserve(2 * kBatchBytes);
    return b;
  });
  auto flush = [&](RowBatch& b) {
    if (b.rows > 0) file.writeRows(b.first, b.bytes.data(), b.rows);
    b.rows = 0;
    b.bytes.clear();
  };
  SeedReceiver<D> into;
  into.prepare = [&](std::size_t total) { file.begin(total); };
  into.write = [&](std::size_t first, const SpacedPoint<D>* seeds, std::size_t n) {
    RowBatch& b = batches.local();
    if (b.rows > 0 && (b.first + b.rows != first || b.bytes.size() >= kBatchBytes)) flush(b);
    if (b.rows == 0) b.first = first;
    const std::size_t rowBytes = file.rowBytes(), at = b.bytes.size();
    b.bytes.resize(at + n * rowBytes);
    for (std::size_t i = 0; i < n; ++i) g.putRow(b.bytes.data() + at + i * rowBytes, first + i, seeds[i]);
    b.rows += n;
  };
  const PointGenerationStats stats =
      generateWellSpacedPointsInto(*geometry.domain, *geometry.spacing, g.report.scale, g.options, g.fixed, into);
  reportGeneration(g, stats, options);
  const auto t0 = std::chrono::steady_clock::now();
  for (RowBatch& b : batches) flush(b);
  file.commit();
  g.report.secondsWrite = stats.secondsMerge + secondsSince(t0);
  g.report.secondsTotal = secondsSince(g.start);
  return std::move(g.report);
}

}  // namespace

Report prepareSpacing(Scene& scene, const GenerateOptions& options) {
  return scene.dimension == 3 ? prepareIn<3>(scene, scene.geometry3, options)
                              : prepareIn<2>(scene, scene.geometry2, options);
}

double spacingAt(const Scene& scene, const Report& prepared, const std::array<double, 3>& x) {
  if (scene.dimension == 3) return prepared.scale * scene.geometry3.spacing->value(Vec<3>{x});
  return prepared.scale * scene.geometry2.spacing->value(Vec<2>{{x[0], x[1]}});
}

SeedSet generate(Scene& scene, const GenerateOptions& options) {
  return scene.dimension == 3 ? generateIn<3>(scene, scene.geometry3, options)
                              : generateIn<2>(scene, scene.geometry2, options);
}

Report generateToFile(Scene& scene, const GenerateOptions& options, const std::string& path, FileGeneration mode) {
  if (mode == FileGeneration::InMemory)
    return scene.dimension == 3 ? generateToFileInMemoryIn<3>(scene, scene.geometry3, options, path)
                                : generateToFileInMemoryIn<2>(scene, scene.geometry2, options, path);
  return scene.dimension == 3 ? generateToFileIn<3>(scene, scene.geometry3, options, path)
                              : generateToFileIn<2>(scene, scene.geometry2, options, path);
}

}  // namespace wellspaced
