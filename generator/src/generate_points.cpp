#include "wellspaced/generator/generate_points.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>

#include "tile_filter.h"
#include "wellspaced/generator/octree.h"

namespace wellspaced {

template <int D>
PointGenerationStats generateWellSpacedPointsInto(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                  double scale, const PointGenerationOptions& options,
                                                  const FixedSeeds<D>& fixed, const SeedReceiver<D>& out) {
  checkGeneration(domain, field, scale, options, fixed);
  PointGenerationStats stats;
  const std::vector<SpacedPoint<D>> fixedSeeds = spacedPointsOf(fixed);
  const int L = options.oversampling;
  auto report = [&](const char* phase, double f) {
    if (options.progress) options.progress(phase, f);
  };

  // 1. The balanced tree approximating g.
  auto t0 = std::chrono::steady_clock::now();
  report("octree", 0);
  // Held so that its leaves are freed before the seeds are merged (the peak memory).
  std::optional<BalancedOctree<D>> tree;
  OctreeOptions treeOptions = treeOptionsOf(options);
  treeOptions.rootSide = octreeRootSide(domain, field, scale, L);
  tree.emplace(domain, field, scale, treeOptions);
  const auto& leaves = tree->leaves();
  stats.octreeLeaves = leaves.size();
  stats.balanceSplits = tree->balanceSplits();
  stats.unresolvedLeaves = tree->unresolvedLeaves();
  stats.octreeDepth = tree->depth();
  stats.secondsOctree = secondsSince(t0);
  if (leaves.empty()) {
    out.prepare(fixedSeeds.size());
    out.write(0, fixedSeeds.data(), fixedSeeds.size());
    stats.points = stats.fixedPoints = fixed.points.size();
    return stats;
  }

  // 2. Tiles: nodes of one level (see planTiles), filtered colour by colour.
  t0 = std::chrono::steady_clock::now();
  int minLeafLevel = kMaxTreeLevel;
  for (const auto& leaf : leaves) minLeafLevel = std::min(minLeafLevel, int(leaf.level));
  const TilePlan plan = planTiles(domain, field, scale, tree->rootSide(), leaves.size(), minLeafLevel, L);
  stats.maxSpacing = plan.maxSpacing;
  stats.tileLevel = plan.level;

  const TileFilter<D> filter(domain, field, scale, L, tree->rootSide(), options.seed, fixed, plan.level, options.strikeSelection,
                             options.gapFilling);
  const std::vector<Tile> tiles = filter.tilesOf(leaves);
  stats.tiles = tiles.size();
  constexpr int kColours = 1 << D;
  std::array<std::vector<std::size_t>, kColours> byColour;
  for (std::size_t t = 0; t < tiles.size(); ++t) byColour[tiles[t].colour].push_back(t);

  std::vector<TileSeeds<D>> seeds(tiles.size());
  // The neighbours' seeds, of the colours filtered before.
  auto seedsOf = [&](std::uint64_t code) -> const TileSeeds<D>* {
    auto it = std::lower_bound(tiles.begin(), tiles.end(), code,
                               [](const Tile& t, std::uint64_t c) { return t.code < c; });
    return it != tiles.end() && it->code == code ? &seeds[std::size_t(it - tiles.begin())] : nullptr;
  };
  std::vector<TileWork> work(tiles.size());
  tbb::enumerable_thread_specific<FilterScratch<D>> scratch;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  std::size_t done = 0;
  for (int colour = 0; colour < kColours; ++colour) {
    report("filter", double(done) / double(tiles.size()));
    const auto& list = byColour[colour];
    arena.execute([&] {
      tbb::parallel_for(
          std::size_t{0}, list.size(),
          [&](std::size_t i) {
            FilterScratch<D>& local = scratch.local();
            work[list[i]] = filter.filter(tiles[list[i]], *tree, seedsOf, local);
            seeds[list[i]] =
                local.acceptedAt(local.pool.keep(local.accepted.data(), local.accepted.data() + local.accepted.size()));
          },
          tbb::simple_partitioner());
    });
    done += list.size();
  }
  report("filter", 1);
  tree.reset();
  for (const TileWork& w : work) addTileWork(stats, w);
  stats.secondsFilter = secondsSince(t0);

  // 3. To the receiver: the fixed seeds, then the tiles' in tile order, in parallel.
  t0 = std::chrono::steady_clock::now();
  std::vector<std::size_t> offset(tiles.size() + 1, fixed.points.size());
  for (std::size_t t = 0; t < tiles.size(); ++t) offset[t + 1] = offset[t] + seeds[t].size;
  const std::size_t total = offset.back();
  out.prepare(total);
  out.write(0, fixedSeeds.data(), fixedSeeds.size());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, tiles.size(), [&](std::size_t t) {
      if (seeds[t].size > 0) out.write(offset[t], seeds[t].data, seeds[t].size);
    });
  });
  scratch.clear();  // the workers' memory, their pools of seeds included
  stats.fixedPoints = fixed.points.size();
  stats.points = total;
  stats.secondsMerge = secondsSince(t0);
  return stats;
}

template <int D>
PointGenerationResult<D> generateWellSpacedPoints(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                  double scale, const PointGenerationOptions& options,
                                                  const FixedSeeds<D>& fixed) {
  PointGenerationResult<D> result;
  const SeedReceiver<D> into = seedVectorsReceiver<D>(result.points, result.spacing);
  result.stats = generateWellSpacedPointsInto(domain, field, scale, options, fixed, into);
  return result;
}

template PointGenerationStats generateWellSpacedPointsInto<2>(const CsgDomain<2>&, const SpacingField<2>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<2>&,
                                                              const SeedReceiver<2>&);
template PointGenerationStats generateWellSpacedPointsInto<3>(const CsgDomain<3>&, const SpacingField<3>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<3>&,
                                                              const SeedReceiver<3>&);
template PointGenerationResult<2> generateWellSpacedPoints<2>(const CsgDomain<2>&, const SpacingField<2>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<2>&);
template PointGenerationResult<3> generateWellSpacedPoints<3>(const CsgDomain<3>&, const SpacingField<3>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<3>&);

}  // namespace wellspaced
