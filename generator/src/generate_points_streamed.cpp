// generateWellSpacedPointsStreamed: the in-memory generation's seeds, block by block in Morton
// order, with the octree and the seeds held only along the front of the work.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "tile_filter.h"
#include "wellspaced/generator/octree.h"

namespace wellspaced {

namespace {

/// A node of the tree that is built on its own (OctreeOptions::blockLevel, blockCode).
struct BlockNode {
  int level = 0;
  std::uint64_t code = 0;
};

/// What the counting pass learns of the whole tree, block by block.
struct LeafCount {
  std::vector<BlockNode> blocks;  ///< a partition of the root cube, in Morton order
  std::uint64_t leaves = 0, balanceSplits = 0, unresolvedLeaves = 0;
  int minLeafLevel = kMaxTreeLevel;
  int depth = 0;
  double covered = 0;  ///< fraction of the root cube counted (for the progress)
};

/// The octree of a generation, built one block at a time.
template <int D>
class BlockBuilder {
 public:
  BlockBuilder(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
               const PointGenerationOptions& options)
      : domain_(domain), field_(field), scale_(scale), options_(options),
        rootSide_(octreeRootSide(domain, field, scale, options.oversampling, options.threads)),
        coarsest_(BalancedOctree<D>::coarsestLeafLevel(domain, field, scale, options.oversampling, rootSide_)),
        maxLeaves_(treeOptionsOf(options).maxLeaves) {}

  int coarsestLeafLevel() const { return coarsest_; }
  /// The side of every block's tree's root (octreeRootSide, computed once).
  double rootSide() const { return rootSide_; }

  /// @brief The global tree's leaves inside the block.
  /// @param maxLeaves refuse (LimitError) a block of more leaves
  std::unique_ptr<BalancedOctree<D>> build(const BlockNode& block, std::uint64_t maxLeaves) const {
    OctreeOptions o = treeOptionsOf(options_);
    o.maxLeaves = maxLeaves;
    o.blockLevel = block.level;
    o.blockCode = block.code;
    o.rootSide = rootSide_;
    return std::make_unique<BalancedOctree<D>>(domain_, field_, scale_, o);
  }
  std::unique_ptr<BalancedOctree<D>> build(const BlockNode& block) const { return build(block, maxLeaves_); }

  /// @brief Count the leaves of the block, halving it (recursively, in Morton order) while it
  /// holds more than options.blockLeaves and lies above the coarsest leaf level.
  /// @throw LimitError when the tree needs more leaves than the limit
  void count(const BlockNode& block, LeafCount& out) const {
    std::unique_ptr<BalancedOctree<D>> tree;
    if (block.level < coarsest_) {
      try {
        tree = build(block, std::min(options_.blockLeaves, maxLeaves_));
      } catch (const LimitError&) {
        for (std::uint64_t c = 0; c < (std::uint64_t{1} << D); ++c) count({block.level + 1, block.code << D | c}, out);
        return;
      }
    } else {
      tree = build(block);
    }
    out.blocks.push_back(block);
    out.leaves += tree->leaves().size();
    out.balanceSplits += tree->stats().blockBalanceSplits;
    out.unresolvedLeaves += tree->stats().blockUnresolvedLeaves;
    for (const OctreeLeaf& leaf : tree->leaves()) {
      out.minLeafLevel = std::min(out.minLeafLevel, int(leaf.level));
      out.depth = std::max(out.depth, int(leaf.level));
    }
    out.covered += 1.0 / double(std::uint64_t{1} << (D * block.level));
    if (out.leaves > maxLeaves_)
      throw LimitError("the spacing needs more than " + formatCount(double(out.leaves)) +
                       " octree leaves, more than the limit " + formatCount(double(maxLeaves_)) +
                       "; coarsen the spacing or raise the point limit");
    if (options_.progress) options_.progress("octree", out.covered);
  }

 private:
  const CsgDomain<D>& domain_;
  const SpacingField<D>& field_;
  double scale_;
  const PointGenerationOptions& options_;
  double rootSide_;
  int coarsest_;
  std::uint64_t maxLeaves_;
};

/// The second pass: the blocks in Morton order, each one's tiles filtered (after the tiles they
/// depend on) and handed to the sink.
template <int D>
class BlockStream {
 public:
  /// @param blocks a partition of the root cube in Morton order, at levels <= the tile level
  BlockStream(const BlockBuilder<D>& builder, const TileFilter<D>& filter, int tileLevel,
              const std::vector<BlockNode>& blocks, int threads, const SeedSink<D>& sink,
              PointGenerationStats& stats)
      : builder_(builder), filter_(filter), tileLevel_(tileLevel), sink_(sink), stats_(stats),
        arena_(threads > 0 ? threads : tbb::task_arena::automatic) {
    for (const BlockNode& b : blocks) {
      Block block;
      block.node = b;
      block.firstTile = b.code << (D * (tileLevel - b.level));
      blocks_.push_back(std::move(block));
    }
  }

  /// Filter and emit every block. @param progress as PointGenerationOptions::progress
  void run(const ProgressFn& progress) {
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      if (progress) progress("filter", double(b) / double(blocks_.size()));
      finish(b);
    }
    if (progress) progress("filter", 1);
  }

 private:
  struct Block {
    BlockNode node;
    std::uint64_t firstTile = 0;  ///< its first tile code (it holds the tiles up to the next block's)
    bool built = false;           ///< built once: its tiles are known
    std::unique_ptr<BalancedOctree<D>> tree;  ///< until all its tiles are filtered
    std::vector<Tile> tiles;      ///< until the block is emitted
    std::size_t unfiltered = 0;
  };
  struct FilteredTile {
    std::vector<SpacedPoint<D>> seeds;  ///< until emitted and read by every neighbour of higher colour
    TileSeeds<D> view;
    bool emitted = false;
  };

  std::size_t blockOf(std::uint64_t tileCode) const {
    const auto it = std::upper_bound(blocks_.begin(), blocks_.end(), tileCode,
                                     [](std::uint64_t c, const Block& b) { return c < b.firstTile; });
    return std::size_t(it - blocks_.begin()) - 1;
  }

  void ensureBuilt(std::size_t b) {
    Block& block = blocks_[b];
    if (block.built) return;
    const auto t0 = std::chrono::steady_clock::now();
    block.tree = builder_.build(block.node);
    block.tiles = filter_.tilesOf(block.tree->leaves());
    block.unfiltered = block.tiles.size();
    block.built = true;
    stats_.tiles += block.tiles.size();
    if (block.tiles.empty()) block.tree.reset();
    stats_.secondsOctree += secondsSince(t0);
  }

  /// The tile with this code among the tiles of a built block not emitted yet, or nullptr.
  const Tile* findTile(std::size_t b, std::uint64_t code) const {
    const auto& tiles = blocks_[b].tiles;
    const auto it = std::lower_bound(tiles.begin(), tiles.end(), code,
                                     [](const Tile& t, std::uint64_t c) { return t.code < c; });
    return it != tiles.end() && it->code == code ? &*it : nullptr;
  }

  /// Call f(code) for each tile position sharing a face, edge or corner with the tile.
  template <class F>
  void forEachNeighbour(std::uint64_t code, const F& f) const {
    forEachAdjacentCell<D>(tileLevel_, code, [&](int step, std::uint64_t n) {
      if (step != kSelfStep<D>) f(n);
    });
  }

  /// Queue the tile (a tile with leaves, not filtered yet) after the tiles it depends on.
  void require(std::uint64_t code, std::vector<std::uint64_t>& order, std::unordered_set<std::uint64_t>& queued) {
    if (!queued.insert(code).second) return;
    const int colour = TileFilter<D>::colourOf(code);
    forEachNeighbour(code, [&](std::uint64_t n) {
      if (TileFilter<D>::colourOf(n) > colour || filtered_.count(n)) return;
      const std::size_t b = blockOf(n);
      ensureBuilt(b);
      if (findTile(b, n)) require(n, order, queued);
    });
    order.push_back(code);
  }

  /// Filter what block b needs, emit its tiles, free what no longer serves.
  void finish(std::size_t b) {
    ensureBuilt(b);
    auto t0 = std::chrono::steady_clock::now();
    const double octreeBefore = stats_.secondsOctree;  // the blocks built on demand are octree time
    std::vector<std::uint64_t> order;
    std::unordered_set<std::uint64_t> queued;
    for (const Tile& t : blocks_[b].tiles)
      if (!filtered_.count(t.code)) require(t.code, order, queued);
    filterAll(order);
    stats_.secondsFilter += secondsSince(t0) - (stats_.secondsOctree - octreeBefore);

    t0 = std::chrono::steady_clock::now();
    for (const Tile& t : blocks_[b].tiles) {
      FilteredTile& tile = filtered_.at(t.code);
      sink_(tile.seeds.data(), tile.seeds.size());
      stats_.points += tile.seeds.size();
      tile.emitted = true;
      front_.push_back(t.code);
    }
    stats_.secondsMerge += secondsSince(t0);

    for (std::uint64_t code : order) {
      Block& block = blocks_[blockOf(code)];
      if (--block.unfiltered == 0) block.tree.reset();
    }
    // Its tiles are all filtered and emitted: the filtered tiles answer for them from now on.
    std::vector<Tile>().swap(blocks_[b].tiles);
    releaseFront();
  }

  /// Filter the queued tiles, colour by colour, those of one colour in parallel (the order
  /// holds every tile after those it depends on, so each colour's dependencies are done).
  void filterAll(const std::vector<std::uint64_t>& order) {
    constexpr int kColours = 1 << D;
    std::array<std::vector<std::pair<const Tile*, std::size_t>>, kColours> byColour;
    for (std::uint64_t code : order) {
      const std::size_t b = blockOf(code);
      const Tile* tile = findTile(b, code);
      byColour[tile->colour].push_back({tile, b});
      filtered_.emplace(code, FilteredTile{});  // before the parallel loops: no rehash during them
    }
    auto seedsOf = [&](std::uint64_t code) -> const TileSeeds<D>* {
      const auto it = filtered_.find(code);
      return it != filtered_.end() ? &it->second.view : nullptr;
    };
    for (const auto& list : byColour) {
      std::vector<TileWork> work(list.size());
      arena_.execute([&] {
        tbb::parallel_for(
            std::size_t{0}, list.size(),
            [&](std::size_t i) {
              const auto [tile, b] = list[i];
              FilterScratch<D>& local = scratch_.local();
              work[i] = filter_.filter(*tile, *blocks_[b].tree, seedsOf, local);
              FilteredTile& out = filtered_.find(tile->code)->second;
              out.seeds.assign(local.accepted.begin(), local.accepted.end());
              out.view = local.acceptedAt(out.seeds.data());
            },
            tbb::simple_partitioner());
      });
      for (const TileWork& w : work) addTileWork(stats_, w);
    }
  }

  /// Free the seeds of the emitted tiles whose neighbours of higher colour are all filtered (or
  /// known to have no leaves): nothing reads them any more.
  void releaseFront() {
    std::size_t kept = 0;
    for (std::uint64_t code : front_) {
      const int colour = TileFilter<D>::colourOf(code);
      bool read = false;
      forEachNeighbour(code, [&](std::uint64_t n) {
        if (read || TileFilter<D>::colourOf(n) < colour || filtered_.count(n)) return;
        const std::size_t b = blockOf(n);
        read = !blocks_[b].built || findTile(b, n);
      });
      if (read) {
        front_[kept++] = code;
      } else {
        FilteredTile& tile = filtered_.at(code);
        std::vector<SpacedPoint<D>>().swap(tile.seeds);
        tile.view = {};
      }
    }
    front_.resize(kept);
  }

  const BlockBuilder<D>& builder_;
  const TileFilter<D>& filter_;
  int tileLevel_;
  const SeedSink<D>& sink_;
  PointGenerationStats& stats_;
  tbb::task_arena arena_;
  tbb::enumerable_thread_specific<FilterScratch<D>> scratch_;
  std::vector<Block> blocks_;
  std::unordered_map<std::uint64_t, FilteredTile> filtered_;  ///< every tile filtered so far
  std::vector<std::uint64_t> front_;  ///< emitted tiles whose seeds are kept
};

}  // namespace

template <int D>
PointGenerationStats generateWellSpacedPointsStreamed(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                      double scale, const PointGenerationOptions& options,
                                                      const FixedSeeds<D>& fixed, const SeedSink<D>& sink) {
  checkGeneration(domain, field, scale, options, fixed);
  PointGenerationStats stats;

  // 1. Count the leaves (the tile level depends on the count), blocks halved until they fit.
  auto t0 = std::chrono::steady_clock::now();
  if (options.progress) options.progress("octree", 0);
  const BlockBuilder<D> builder(domain, field, scale, options);
  LeafCount count;
  builder.count(BlockNode{}, count);
  stats.octreeLeaves = count.leaves;
  stats.balanceSplits = count.balanceSplits;
  stats.unresolvedLeaves = count.unresolvedLeaves;
  stats.octreeDepth = count.depth;
  stats.secondsOctree = secondsSince(t0);
  stats.fixedPoints = stats.points = fixed.points.size();
  t0 = std::chrono::steady_clock::now();
  const std::vector<SpacedPoint<D>> fixedSeeds = spacedPointsOf(fixed);
  sink(fixedSeeds.data(), fixedSeeds.size());
  stats.secondsMerge = secondsSince(t0);
  if (count.leaves == 0) return stats;

  // 2. The same tiles as in memory; blocks merged up to the tile level so that each holds whole
  // tiles (a partition in Morton order still).
  const TilePlan plan = planTiles(domain, field, scale, builder.rootSide(), count.leaves, count.minLeafLevel,
                                  options.oversampling);
  stats.maxSpacing = plan.maxSpacing;
  stats.tileLevel = plan.level;
  std::vector<BlockNode> blocks;
  for (const BlockNode& b : count.blocks) {
    const int level = std::min(b.level, plan.level);
    const BlockNode merged{level, b.code >> (D * (b.level - level))};
    if (blocks.empty() || blocks.back().level != merged.level || blocks.back().code != merged.code)
      blocks.push_back(merged);
  }
  stats.blocks = blocks.size();
  const TileFilter<D> filter(domain, field, scale, options.oversampling, builder.rootSide(), options.seed, fixed, plan.level,
                             options.strikeSelection, options.gapFilling);
  BlockStream<D> stream(builder, filter, plan.level, blocks, options.threads, sink, stats);
  stream.run(options.progress);
  return stats;
}

template PointGenerationStats generateWellSpacedPointsStreamed<2>(const CsgDomain<2>&, const SpacingField<2>&, double,
                                                                  const PointGenerationOptions&, const FixedSeeds<2>&,
                                                                  const SeedSink<2>&);
template PointGenerationStats generateWellSpacedPointsStreamed<3>(const CsgDomain<3>&, const SpacingField<3>&, double,
                                                                  const PointGenerationOptions&, const FixedSeeds<3>&,
                                                                  const SeedSink<3>&);

}  // namespace wellspaced
