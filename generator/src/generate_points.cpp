#include "wellspaced/generator/generate_points.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>

#include "code_index.h"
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
  treeOptions.rootSide = octreeRootSide(domain, field, scale, L, options.threads);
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

  // 2. Tiles: nodes of one level (see planTiles), each filtered once its neighbours of lower
  // colour are.
  t0 = std::chrono::steady_clock::now();
  const TilePlan plan = planTiles(domain, field, scale, tree->rootSide(), leaves.size(), tree->shallowestLeafLevel(), L);
  stats.maxSpacing = plan.maxSpacing;
  stats.tileLevel = plan.level;

  const TileFilter<D> filter(domain, field, scale, L, tree->rootSide(), options.seed, fixed, plan.level, options.strikeSelection,
                             options.gapFilling);
  const std::vector<Tile> tiles = filter.tilesOf(leaves);
  stats.tiles = tiles.size();
  const CodeIndex tileByCode(tiles.size(), filter.tileCodes(), [&](std::size_t t) { return tiles[t].code; });
  auto tileIndexOf = [&](std::uint64_t code) -> long {
    const auto [first, last] = tileByCode.itemsOf(code);
    return first != last ? long(*first) : -1;
  };
  std::vector<TileSeeds<D>> seeds(tiles.size());
  // The neighbours' seeds, of the colours filtered before.
  auto seedsOf = [&](std::uint64_t code) -> const TileSeeds<D>* {
    const long t = tileIndexOf(code);
    return t >= 0 ? &seeds[std::size_t(t)] : nullptr;
  };
  // A tile's seeds depend only on its neighbours of lower colour (TileFilter): each tile waits
  // for those, and its neighbours of higher colour (later[firstLater[t] .. firstLater[t + 1])) for it.
  // No barrier after each colour: measured, 5-6 interleaved runs, medians, the filter phase of
  // the 10^6 cube 0.172 -> 0.165 s, of the graded scene with sizes halved 0.971 -> 0.961 s.
  std::vector<std::size_t> firstLater(tiles.size() + 1, 0);
  std::vector<std::uint32_t> later;
  const std::unique_ptr<std::atomic<int>[]> waiting(new std::atomic<int>[tiles.size()]);
  for (std::size_t t = 0; t < tiles.size(); ++t) waiting[t].store(0, std::memory_order_relaxed);
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    forEachAdjacentCell<D>(plan.level, tiles[t].code, [&](int, std::uint64_t code) {
      const long u = tileIndexOf(code);
      if (u < 0 || tiles[std::size_t(u)].colour <= tiles[t].colour) return;
      later.push_back(std::uint32_t(u));
      waiting[std::size_t(u)].fetch_add(1, std::memory_order_relaxed);
    });
    firstLater[t + 1] = later.size();
  }
  std::vector<TileWork> work(tiles.size());
  tbb::enumerable_thread_specific<FilterScratch<D>> scratch;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  // Progress from the calling thread only (it takes tiles too): the callback need not be
  // thread-safe.
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<std::size_t> done{0};
  report("filter", 0);
  tbb::task_group group;
  std::function<void(std::size_t)> filterTile = [&](std::size_t t) {
    FilterScratch<D>& local = scratch.local();
    work[t] = filter.filter(tiles[t], *tree, seedsOf, local);
    seeds[t] = local.acceptedAt(local.pool.keep(local.accepted.data(), local.accepted.data() + local.accepted.size()));
    // Released (acq_rel): the neighbour that starts reads this tile's seeds.
    for (std::size_t k = firstLater[t]; k < firstLater[t + 1]; ++k)
      if (waiting[later[k]].fetch_sub(1, std::memory_order_acq_rel) == 1) group.run([&, u = later[k]] { filterTile(u); });
    const std::size_t finished = done.fetch_add(1, std::memory_order_relaxed) + 1;
    if (std::this_thread::get_id() == caller) report("filter", double(finished) / double(tiles.size()));
  };
  arena.execute([&] {
    for (std::size_t t = 0; t < tiles.size(); ++t)
      if (waiting[t].load(std::memory_order_relaxed) == 0) group.run([&, t] { filterTile(t); });
    group.wait();
  });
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
