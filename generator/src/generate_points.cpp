#include "wellspaced/generator/generate_points.h"

#include <sys/mman.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <stdexcept>
#include <utility>

#include "wellspaced/errors.h"
#include "wellspaced/generator/octree.h"
#include "wellspaced/generator/point_limit.h"
#include "wellspaced/generator/random.h"
#include "format_count.h"
#include "seed_index.h"

namespace wellspaced {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The filter's unit of work: the leaves under one tree node of the tile level.
struct Tile {
  std::uint64_t code = 0;     ///< Morton code at the tile level
  std::size_t leafBegin = 0;  ///< its leaves are a contiguous Morton range
  std::size_t leafEnd = 0;
  int colour = 0;             ///< parity class: tiles of one colour are filtered independently
};

/// The seeds a tile accepted, in the order it accepted them (in a worker's SeedPool).
template <int D>
struct TileSeeds {
  const SpacedPoint<D>* begin() const { return data; }
  const SpacedPoint<D>* end() const { return data + size; }
  const SpacedPoint<D>* data = nullptr;
  std::size_t size = 0;
};

/// Ask the kernel to back the whole 2 MiB pages of [data, data + bytes) with huge pages: the
/// first touch of fresh 4 KiB pages dominates filling a large array (measured: 0.22 s against
/// 0.03 s for 24 MB on the benchmark machine).
void adviseHugePages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// The tiles' seeds of one worker, in blocks of huge pages that live until the seeds are merged:
/// no allocation per tile, few page faults (they dominate filling fresh memory), and the blocks
/// are mapped directly, so that freeing them returns them to the system (malloc may keep them).
template <int D>
class SeedPool {
 public:
  SeedPool() = default;
  SeedPool(const SeedPool&) = delete;
  SeedPool& operator=(const SeedPool&) = delete;
  ~SeedPool() {
    for (const auto& [block, bytes] : blocks_) munmap(block, bytes);
  }

  /// Copy [first, last) into the pool; the copy stays valid as long as the pool.
  /// @throw std::bad_alloc if the system refuses the memory
  TileSeeds<D> keep(const SpacedPoint<D>* first, const SpacedPoint<D>* last) {
    const std::size_t n = std::size_t(last - first);
    if (n > room_) {
      const std::size_t bytes = (n * sizeof(SpacedPoint<D>) / kHugePage + 1) * kHugePage;
      void* block = mapAligned(bytes);
      blocks_.emplace_back(block, bytes);
      next_ = static_cast<SpacedPoint<D>*>(block);
      room_ = bytes / sizeof(SpacedPoint<D>);
    }
    SpacedPoint<D>* copy = std::uninitialized_copy(first, last, next_) - n;
    next_ += n;
    room_ -= n;
    return {copy, n};
  }

 private:
  static constexpr std::size_t kHugePage = std::size_t{1} << 21;

  /// bytes (a multiple of kHugePage) of fresh memory at a huge page boundary, advised to use
  /// huge pages.
  static void* mapAligned(std::size_t bytes) {
    void* raw = mmap(nullptr, bytes + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    const std::uintptr_t start = reinterpret_cast<std::uintptr_t>(raw);
    const std::uintptr_t aligned = (start + kHugePage - 1) & ~(kHugePage - 1);
    const std::size_t head = aligned - start;  // unmap what sticks out on either side
    if (head > 0) munmap(raw, head);
    munmap(reinterpret_cast<void*>(aligned + bytes), kHugePage - head);
    adviseHugePages(reinterpret_cast<void*>(aligned), bytes);
    return reinterpret_cast<void*>(aligned);
  }

  std::vector<std::pair<void*, std::size_t>> blocks_;  ///< (start, bytes)
  SpacedPoint<D>* next_ = nullptr;
  std::size_t room_ = 0;  ///< seeds that still fit in the last block
};

/// What filtering one tile found and cost (thread seconds).
struct TileWork {
  std::uint64_t candidates = 0;
  std::uint64_t haloSeeds = 0;
  double secondsCandidates = 0;
  double secondsHalo = 0;
  double secondsSelect = 0;
};

/// A worker's memory, reused from tile to tile (nothing in it outlives a tile).
template <int D>
struct FilterScratch {
  std::vector<SpacedPoint<D>> drawn;    ///< the candidates, in generation order
  std::vector<std::uint16_t> priority;  ///< of drawn[i]
  int bucketBits = 1;                   ///< the priority's top bits the counting sort uses
  std::vector<std::uint32_t> bucketStart;
  std::vector<Vec<D>> corners;          ///< of a leaf's stratified cells, plus half a hash unit
  std::vector<SpacedPoint<D>> ordered;  ///< drawn, in priority order
  std::vector<SpacedPoint<D>> halo;     ///< neighbour and fixed seeds that can conflict
  std::vector<SpacedPoint<D>> accepted; ///< the tile's seeds, then kept in the pool
  TileSeedGrid<D> seeds;
  SeedPool<D> pool;                     ///< the seeds of the worker's tiles, until the merge
};

/// The oversampling and the greedy filter of one tile at a time. A tile's seeds depend only on
/// its own leaves, the fixed seeds and the seeds of its neighbours of lower colour: any schedule
/// that filters a tile after those neighbours gives the same seeds.
template <int D>
class TileFilter {
 public:
  TileFilter(const BalancedOctree<D>& tree, const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
             int oversampling, std::uint64_t seed, const FixedSeeds<D>& fixed, int tileLevel)
      : tree_(tree), domain_(domain), field_(field), scale_(scale), oversampling_(oversampling),
        seedHash_(mix64(seed)), fixed_(fixed), tileLevel_(tileLevel) {
    const auto& leaves = tree.leaves();
    const int tileShift = D * (kMaxTreeLevel - tileLevel);
    for (std::size_t i = 0; i < leaves.size(); ++i) {
      const std::uint64_t code = leaves[i].code >> tileShift;
      if (tiles_.empty() || tiles_.back().code != code) {
        if (!tiles_.empty()) tiles_.back().leafEnd = i;
        const ICoord<D> c = mortonDecode<D>(code);
        int colour = 0;
        for (int k = 0; k < D; ++k) colour |= int(c[k] & 1) << k;
        tiles_.push_back({code, i, i, colour});
      }
    }
    if (!tiles_.empty()) tiles_.back().leafEnd = leaves.size();
    cellsPerLeaf_ = 1;
    for (int k = 0; k < D; ++k) cellsPerLeaf_ *= oversampling;
    for (const Tile& t : tiles_)
      if (double(t.leafEnd - t.leafBegin) * cellsPerLeaf_ >= 4294967296.0)
        throw LimitError("a filter tile holds " + formatCount(double(t.leafEnd - t.leafBegin) * cellsPerLeaf_) +
                         " candidates, more than 2^32; the spacing varies too much for one tile");
    // The lower corner of stratified cell j of a leaf (axis 0 fastest), in cells, plus half a
    // hash step (candidates at the centres of the 2^kBitsPerAxis steps per axis).
    cellOffsets_.resize(std::size_t(cellsPerLeaf_));
    for (int j = 0; j < cellsPerLeaf_; ++j)
      for (int k = 0, rest = j; k < D; ++k, rest /= oversampling)
        cellOffsets_[j][k] = rest % oversampling + 0.5 * kAxisUnit;
    fixedByTile_.resize(fixed.points.size());
    for (std::uint32_t i = 0; i < fixed.points.size(); ++i) fixedByTile_[i] = {tileOf(fixed.points[i]), i};
    std::sort(fixedByTile_.begin(), fixedByTile_.end());
  }

  const std::vector<Tile>& tiles() const { return tiles_; }

  /// Filter tile t into out; done holds the seeds of the tiles filtered before (those of its
  /// neighbours of lower colour are read).
  TileWork filter(std::size_t t, const std::vector<TileSeeds<D>>& done, FilterScratch<D>& scratch,
                  TileSeeds<D>& out) const {
    TileWork work;
    auto t0 = std::chrono::steady_clock::now();
    const Tile& tile = tiles_[t];
    const ICoord<D> tc = mortonDecode<D>(tile.code);
    const AABB<D> tileBox = tree_.nodeBox(tileLevel_, tc);
    const Interval g = field_.bounds(tileBox);
    const double gTop = scale_ * g.hi;
    // A constant field has tight bounds: then no candidate needs field.value().
    const double constantG = g.lo == g.hi ? scale_ * g.lo : 0;
    scratch.seeds.reset(gTop);
    drawCandidates(tile, constantG, scratch);
    work.candidates = scratch.drawn.size();
    orderCandidates(scratch);
    auto t1 = std::chrono::steady_clock::now();
    work.secondsCandidates = std::chrono::duration<double>(t1 - t0).count();

    // The seeds that can conflict with a candidate: closer than its g <= gTop to the tile.
    gatherHalo(tile, tileBox.expanded(gTop), done, scratch.halo);
    for (const SpacedPoint<D>& s : scratch.halo) scratch.seeds.announce(AABB<D>{s.x, s.x}, s.g, s.g, 1);
    scratch.seeds.layOut();
    for (const SpacedPoint<D>& s : scratch.halo) scratch.seeds.insert(s.x, s.g);
    work.haloSeeds = scratch.halo.size();
    auto t2 = std::chrono::steady_clock::now();
    work.secondsHalo = std::chrono::duration<double>(t2 - t1).count();

    // The greedy maximal independent set in priority order.
    scratch.accepted.clear();
    for (const SpacedPoint<D>& c : scratch.ordered) {
      if (scratch.seeds.conflicts(c.x, c.g)) continue;
      scratch.seeds.insert(c.x, c.g);
      scratch.accepted.push_back(c);
    }
    out = scratch.pool.keep(scratch.accepted.data(), scratch.accepted.data() + scratch.accepted.size());
    work.secondsSelect = secondsSince(t2);
    return work;
  }

 private:
  /// One uniform candidate per stratified cell of each leaf, kept if inside the domain; the
  /// leaf's box is announced to the seed grid with the range of g of its candidates. Counts the
  /// candidates per priority bucket on the way (about one bucket per candidate).
  void drawCandidates(const Tile& tile, double constantG, FilterScratch<D>& scratch) const {
    const std::size_t most = (tile.leafEnd - tile.leafBegin) * std::size_t(cellsPerLeaf_);
    scratch.drawn.resize(most);
    scratch.priority.resize(most);
    scratch.bucketBits = 1;
    while (scratch.bucketBits < kPriorityBits && (std::size_t{1} << scratch.bucketBits) < most) ++scratch.bucketBits;
    const int shift = kPriorityBits - scratch.bucketBits;
    scratch.bucketStart.assign((std::size_t{1} << scratch.bucketBits) + 1, 0);
    std::uint32_t* count = scratch.bucketStart.data() + 1;
    scratch.corners.resize(std::size_t(cellsPerLeaf_));
    std::size_t n = 0;
    const auto& leaves = tree_.leaves();
    for (std::size_t li = tile.leafBegin; li < tile.leafEnd; ++li) {
      const OctreeLeaf& leaf = leaves[li];
      const AABB<D> box = tree_.leafBox(leaf);
      const double cell = (box.hi[0] - box.lo[0]) / oversampling_;
      const double unit = cell * kAxisUnit;
      for (int j = 0; j < cellsPerLeaf_; ++j)
        for (int k = 0; k < D; ++k) scratch.corners[j][k] = box.lo[k] + cell * cellOffsets_[j][k];
      const std::uint64_t leafHash =
          mix64(seedHash_ ^ nodeKey<D>(leaf.level, leaf.code >> (D * (kMaxTreeLevel - leaf.level))));
      // Where the field's bounds are tight over the leaf (a constant term decides the min), g
      // is known without evaluating it at each candidate.
      double leafG = constantG;
      if (leafG == 0) {
        const Interval b = field_.bounds(box);
        if (b.lo == b.hi) leafG = scale_ * b.lo;
      }
      const std::size_t first = n;
      double gLo = leafG, gHi = leafG;
      for (int j = 0; j < cellsPerLeaf_; ++j) {
        // One hash: the D coordinates in the cell (kBitsPerAxis bits each) and the priority
        // (the top kPriorityBits).
        const std::uint64_t h = mix64(leafHash + std::uint64_t(j));
        Vec<D> x;
        for (int k = 0; k < D; ++k)
          x[k] = scratch.corners[j][k] + unit * double(std::int64_t((h >> (kBitsPerAxis * k)) & kAxisMask));
        if (!leaf.inside && !domain_.contains(x)) continue;
        double gx = leafG;
        if (leafG == 0) {
          gx = scale_ * field_.value(x);
          gLo = n == first ? gx : std::min(gLo, gx);
          gHi = std::max(gHi, gx);
        }
        const std::uint32_t priority = std::uint32_t(h >> (64 - kPriorityBits));
        scratch.drawn[n] = {x, gx};
        scratch.priority[n] = priority;
        ++count[priority >> shift];
        ++n;
      }
      if (n > first) scratch.seeds.announce(box, gLo, gHi, n - first);
    }
    scratch.drawn.resize(n);
    scratch.priority.resize(n);
  }

  /// The candidates in priority order: a counting sort on the priorities, ties in generation
  /// order (a random order fixed by the seed; a tile rarely has more than 2^16 candidates).
  static void orderCandidates(FilterScratch<D>& scratch) {
    auto& start = scratch.bucketStart;
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    const int shift = kPriorityBits - scratch.bucketBits;
    const std::size_t n = scratch.drawn.size();
    scratch.ordered.resize(n);
    for (std::size_t i = 0; i < n; ++i) scratch.ordered[start[scratch.priority[i] >> shift]++] = scratch.drawn[i];
  }

  /// The fixed seeds of the tile and its neighbours, and the seeds of its neighbours of lower
  /// colour, that lie in halo.
  void gatherHalo(const Tile& tile, const AABB<D>& halo, const std::vector<TileSeeds<D>>& done,
                  std::vector<SpacedPoint<D>>& out) const {
    out.clear();
    const ICoord<D> tc = mortonDecode<D>(tile.code);
    for (int offset = 0; offset < (D == 3 ? 27 : 9); ++offset) {
      ICoord<D> n = tc;
      bool valid = true, self = true;
      for (int k = 0, o = offset; k < D; ++k, o /= 3) {
        const long v = long(tc[k]) + (o % 3) - 1;
        valid = valid && v >= 0 && v < (long(1) << tileLevel_);
        self = self && (o % 3) == 1;
        n[k] = std::uint32_t(v);
      }
      if (!valid) continue;
      const std::uint64_t code = mortonEncode<D>(n);
      for (auto it = std::lower_bound(fixedByTile_.begin(), fixedByTile_.end(), std::make_pair(code, 0u));
           it != fixedByTile_.end() && it->first == code; ++it)
        if (halo.contains(fixed_.points[it->second])) out.push_back({fixed_.points[it->second], fixed_.spacing[it->second]});
      if (self) continue;
      const long nt = findTile(code);
      if (nt < 0 || tiles_[nt].colour > tile.colour) continue;
      // The neighbour's seeds lie in its box, so only the axes where it is offset can leave the
      // halo; appended without a branch (about one seed in five passes, unpredictably).
      std::array<double, D> lo, hi;
      for (int k = 0; k < D; ++k) {
        const int o = offset / (k == 0 ? 1 : k == 1 ? 3 : 9) % 3;
        lo[k] = o == 0 ? halo.lo[k] : -std::numeric_limits<double>::infinity();
        hi[k] = o == 2 ? halo.hi[k] : std::numeric_limits<double>::infinity();
      }
      std::size_t kept = out.size();
      out.resize(kept + done[nt].size);
      for (const SpacedPoint<D>& s : done[nt]) {
        bool in = true;
        for (int k = 0; k < D; ++k) in &= (s.x[k] >= lo[k]) & (s.x[k] <= hi[k]);
        out[kept] = s;
        kept += in;
      }
      out.resize(kept);
    }
  }

  long findTile(std::uint64_t code) const {
    auto it = std::lower_bound(tiles_.begin(), tiles_.end(), code, [](const Tile& t, std::uint64_t c) { return t.code < c; });
    return it != tiles_.end() && it->code == code ? long(it - tiles_.begin()) : -1;
  }
  /// The tile holding x (also tiles without leaves; points outside the root go to its border).
  std::uint64_t tileOf(const Vec<D>& x) const {
    const double side = tree_.side(tileLevel_);
    const long last = (long(1) << tileLevel_) - 1;
    ICoord<D> c;
    for (int k = 0; k < D; ++k)
      c[k] = std::uint32_t(std::clamp(long(std::floor((x[k] - tree_.rootLo()[k]) / side)), 0L, last));
    return mortonEncode<D>(c);
  }

  static constexpr int kPriorityBits = 16;
  static constexpr int kBitsPerAxis = (64 - kPriorityBits) / D;
  static constexpr double kAxisUnit = 1.0 / double(std::uint64_t{1} << kBitsPerAxis);
  static constexpr std::uint64_t kAxisMask = (std::uint64_t{1} << kBitsPerAxis) - 1;

  const BalancedOctree<D>& tree_;
  const CsgDomain<D>& domain_;
  const SpacingField<D>& field_;
  double scale_;
  int oversampling_;
  int cellsPerLeaf_ = 1;
  std::uint64_t seedHash_;
  const FixedSeeds<D>& fixed_;
  int tileLevel_;
  std::vector<Tile> tiles_;
  std::vector<std::array<double, D>> cellOffsets_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fixedByTile_;  ///< (tile code, fixed seed)
};

}  // namespace

template <int D>
PointGenerationResult<D> generateWellSpacedPoints(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                  double scale, const PointGenerationOptions& options,
                                                  const FixedSeeds<D>& fixed) {
  if (fixed.points.size() != fixed.spacing.size())
    throw std::invalid_argument("fixed seeds: " + std::to_string(fixed.points.size()) + " points but " +
                                std::to_string(fixed.spacing.size()) + " spacing values");
  PointGenerationResult<D> result;
  PointGenerationStats& stats = result.stats;
  const int L = options.oversampling;
  const int cellsPerLeaf = int(std::lround(std::pow(L, D)));
  auto report = [&](const char* phase, double f) {
    if (options.progress) options.progress(phase, f);
  };

  refuseAbovePointLimit(domain, field, scale, options.maxPoints);

  // 1. The balanced tree approximating g.
  auto t0 = std::chrono::steady_clock::now();
  report("octree", 0);
  OctreeOptions treeOptions;
  treeOptions.oversampling = L;
  treeOptions.threads = options.threads;
  // Measured: under one leaf per point at L = 2 (about 28 candidates per point); 4 leaves per
  // point is far above what any spacing produces, so this refuses only oversized requests.
  treeOptions.maxLeaves = options.maxPoints * 4;
  // Held so that its leaves are freed before the seeds are merged (the peak memory).
  std::optional<BalancedOctree<D>> tree;
  tree.emplace(domain, field, scale, treeOptions);
  const auto& leaves = tree->leaves();
  stats.octreeLeaves = leaves.size();
  stats.balanceSplits = tree->balanceSplits();
  stats.unresolvedLeaves = tree->unresolvedLeaves();
  stats.octreeDepth = tree->depth();
  stats.candidatesGenerated = std::uint64_t(cellsPerLeaf) * leaves.size();
  stats.secondsOctree = secondsSince(t0);
  if (leaves.empty()) {
    result.points = fixed.points;
    result.spacing = fixed.spacing;
    stats.points = stats.fixedPoints = fixed.points.size();
    return result;
  }

  // 2. Tiles: nodes of one level, no smaller than the largest g (so that same-colour tiles, one
  // tile apart, cannot conflict) and no smaller than any leaf (so a leaf lies in one tile).
  t0 = std::chrono::steady_clock::now();
  const AABB<D> rootBox = tree->nodeBox(0, ICoord<D>{});
  const double gMax = scale * field.bounds(rootBox).hi;
  stats.maxSpacing = gMax;
  int tileLevel = 0;
  while (tileLevel < kMaxTreeLevel && tree->side(tileLevel + 1) >= gMax) ++tileLevel;
  int minLeafLevel = kMaxTreeLevel;
  for (const auto& leaf : leaves) minLeafLevel = std::min(minLeafLevel, int(leaf.level));
  tileLevel = std::min(tileLevel, minLeafLevel);
  // About 4096 candidates per tile: a tile's candidates and seed grid then stay in the L2 cache
  // (measured: 1.07x faster than 32768, 1.13x than 512; the halo exchange stays cheap), and
  // enough tiles that every colour keeps the workers busy (never depending on the thread count).
  const double targetTiles = std::max(64.0, double(leaves.size()) * cellsPerLeaf / 4096.0);
  tileLevel = std::min(tileLevel, int(std::floor(std::log2(targetTiles) / D)));
  stats.tileLevel = tileLevel;

  const TileFilter<D> filter(*tree, domain, field, scale, L, options.seed, fixed, tileLevel);
  const std::vector<Tile>& tiles = filter.tiles();
  stats.tiles = tiles.size();
  constexpr int kColours = 1 << D;
  std::array<std::vector<std::size_t>, kColours> byColour;
  for (std::size_t t = 0; t < tiles.size(); ++t) byColour[tiles[t].colour].push_back(t);

  std::vector<TileSeeds<D>> seeds(tiles.size());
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
          [&](std::size_t i) { work[list[i]] = filter.filter(list[i], seeds, scratch.local(), seeds[list[i]]); },
          tbb::simple_partitioner());
    });
    done += list.size();
  }
  report("filter", 1);
  tree.reset();
  for (const TileWork& w : work) {
    stats.candidates += w.candidates;
    stats.haloSeeds += w.haloSeeds;
    stats.cpuSecondsCandidates += w.secondsCandidates;
    stats.cpuSecondsHalo += w.secondsHalo;
    stats.cpuSecondsSelect += w.secondsSelect;
  }
  stats.secondsFilter = secondsSince(t0);

  // 3. One result: the fixed seeds, then the tiles' in tile order, copied in parallel.
  t0 = std::chrono::steady_clock::now();
  std::vector<std::size_t> offset(tiles.size() + 1, fixed.points.size());
  for (std::size_t t = 0; t < tiles.size(); ++t) offset[t + 1] = offset[t] + seeds[t].size;
  const std::size_t total = offset.back();
  result.points.reserve(total);
  result.spacing.reserve(total);
  adviseHugePages(result.points.data(), total * sizeof(Vec<D>));
  adviseHugePages(result.spacing.data(), total * sizeof(double));
  result.points.resize(total);
  result.spacing.resize(total);
  std::copy(fixed.points.begin(), fixed.points.end(), result.points.begin());
  std::copy(fixed.spacing.begin(), fixed.spacing.end(), result.spacing.begin());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, tiles.size(), [&](std::size_t t) {
      for (std::size_t i = 0; i < seeds[t].size; ++i) {
        result.points[offset[t] + i] = seeds[t].data[i].x;
        result.spacing[offset[t] + i] = seeds[t].data[i].g;
      }
    });
  });
  scratch.clear();  // the workers' memory, their pools of seeds included
  stats.fixedPoints = fixed.points.size();
  stats.points = total;
  stats.secondsMerge = secondsSince(t0);
  return result;
}

template PointGenerationResult<2> generateWellSpacedPoints<2>(const CsgDomain<2>&, const SpacingField<2>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<2>&);
template PointGenerationResult<3> generateWellSpacedPoints<3>(const CsgDomain<3>&, const SpacingField<3>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<3>&);

}  // namespace wellspaced
