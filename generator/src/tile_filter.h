/// @file tile_filter.h
/// @brief The interior filter's unit of work, shared by the in-memory and the streamed
///        generation: tiles (the leaves under one node of the tile level), the oversampling and
///        greedy selection of one tile (TileFilter), and the choice of the tile level.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "candidate_buckets.h"
#include "candidate_lattice.h"
#include "code_index.h"
#include "format_count.h"
#include "seed_index.h"
#include "stratified_cells.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/generate_points.h"
#include "wellspaced/generator/huge_pages.h"
#include "wellspaced/generator/octree.h"
#include "wellspaced/generator/point_limit.h"
#include "wellspaced/generator/random.h"

namespace wellspaced {

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The filter's unit of work: the leaves under one tree node of the tile level.
struct Tile {
  std::uint64_t code = 0;     ///< Morton code at the tile level
  std::size_t leafBegin = 0;  ///< its leaves are a contiguous Morton range
  std::size_t leafEnd = 0;
  int colour = 0;             ///< parity class: tiles of one colour are filtered independently
};

/// The regions of a tile that order its seeds: 3 slabs per axis (thirds of the tile's side),
/// region index sum over the axes of slab * 3^axis.
template <int D>
constexpr int kTileRegions = D == 3 ? 27 : 9;

/// The index of the region of these slabs (each 0, 1 or 2).
template <int D>
int tileRegion(const std::array<int, D>& slab) {
  int region = 0;
  for (int k = D - 1; k >= 0; --k) region = 3 * region + slab[std::size_t(k)];
  return region;
}

/// The seeds a tile accepted (in memory: in a worker's SeedPool; streamed: in the tile's own
/// vector), by region of the tile and in each in the order it accepted them: a neighbour's halo
/// reads only the regions near it.
template <int D>
struct TileSeeds {
  const SpacedPoint<D>* begin() const { return data; }
  const SpacedPoint<D>* end() const { return data + size; }
  const SpacedPoint<D>* data = nullptr;
  std::size_t size = 0;
  std::array<std::uint32_t, kTileRegions<D> + 1> regionStart{};  ///< region r: [regionStart[r], regionStart[r + 1])
};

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
    for (const auto& [block, bytes] : blocks_) unmapHugePages(block, bytes);
  }

  /// Copy [first, last) into the pool; the copy stays valid as long as the pool.
  /// @throw std::bad_alloc if the system refuses the memory
  const SpacedPoint<D>* keep(const SpacedPoint<D>* first, const SpacedPoint<D>* last) {
    const std::size_t n = std::size_t(last - first);
    if (n > room_) {
      const std::size_t bytes = wholeHugePages(n * sizeof(SpacedPoint<D>));
      void* block = mapHugePages(bytes);
      blocks_.emplace_back(block, bytes);
      next_ = static_cast<SpacedPoint<D>*>(block);
      room_ = bytes / sizeof(SpacedPoint<D>);
    }
    SpacedPoint<D>* copy = std::uninitialized_copy(first, last, next_) - n;
    next_ += n;
    room_ -= n;
    return copy;
  }

 private:
  std::vector<std::pair<void*, std::size_t>> blocks_;  ///< (start, bytes)
  SpacedPoint<D>* next_ = nullptr;
  std::size_t room_ = 0;  ///< seeds that still fit in the last block
};

/// What filtering one tile found and cost (thread seconds).
struct TileWork {
  bool lattice = false;  ///< selected through the lattice of its cells
  std::uint64_t cells = 0;       ///< stratified cells drawn
  std::uint64_t candidates = 0;  ///< of which inside the domain
  std::uint64_t haloSeeds = 0;
  std::uint64_t gapSeeds = 0;  ///< seeds of the gap filling (TileFilter::fillGaps)
  double secondsCandidates = 0;
  double secondsHalo = 0;
  double secondsSelect = 0;
  double secondsGaps = 0;
};

/// The fixed seeds as the generation hands them on (they lead its seeds).
template <int D>
std::vector<SpacedPoint<D>> spacedPointsOf(const FixedSeeds<D>& fixed) {
  std::vector<SpacedPoint<D>> seeds(fixed.points.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) seeds[i] = {fixed.points[i], fixed.spacing[i]};
  return seeds;
}

/// What both generation modes check and refuse before any work.
/// @throw std::invalid_argument unless every fixed seed has its spacing
/// @throw LimitError when the spacing needs more points than options.maxPoints
template <int D>
void checkGeneration(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                     const PointGenerationOptions& options, const FixedSeeds<D>& fixed) {
  if (fixed.points.size() != fixed.spacing.size())
    throw std::invalid_argument("fixed seeds: " + std::to_string(fixed.points.size()) + " points but " +
                                std::to_string(fixed.spacing.size()) + " spacing values");
  refuseAbovePointLimit(domain, field, scale, options.maxPoints, options.threads);
}

/// The octree options of a generation (the whole tree; a block build adds its block).
inline OctreeOptions treeOptionsOf(const PointGenerationOptions& options) {
  OctreeOptions o;
  o.oversampling = options.oversampling;
  o.threads = options.threads;
  // Measured: under one leaf per point at L = 2 (about 28 candidates per point); 4 leaves per
  // point is far above what any spacing produces, so this refuses only oversized requests.
  o.maxLeaves = options.maxPoints * 4;
  return o;
}

/// Add a tile's counts and thread seconds to the generation's.
inline void addTileWork(PointGenerationStats& stats, const TileWork& w) {
  stats.latticeTiles += w.lattice;
  stats.latticeCandidates += w.lattice ? w.candidates : 0;
  stats.candidatesGenerated += w.cells;
  stats.candidates += w.candidates;
  stats.haloSeeds += w.haloSeeds;
  stats.cpuSecondsCandidates += w.secondsCandidates;
  stats.cpuSecondsHalo += w.secondsHalo;
  stats.cpuSecondsSelect += w.secondsSelect;
  stats.gapSeeds += w.gapSeeds;
  stats.cpuSecondsGaps += w.secondsGaps;
}

/// A worker's memory, reused from tile to tile (nothing in it outlives a tile).
template <int D>
struct FilterScratch {
  std::vector<SpacedPoint<D>> drawn;    ///< the candidates, in generation order
  std::vector<std::uint16_t> priority;  ///< of drawn[i]
  int bucketBits = 1;                   ///< the priority's top bits the counting sort uses
  std::vector<std::uint32_t> bucketStart;
  std::vector<Vec<D>> corners;          ///< of a leaf's stratified cells, plus half a hash unit
  std::vector<Vec<D>> leafPoints;         ///< a leaf's candidates inside the domain...
  std::vector<int> leafCells;             ///< ...their cells...
  std::vector<std::uint64_t> leafHashes;  ///< ...their hashes...
  std::vector<double> leafValues;         ///< ...and (a graded leaf) their values of the leaf's field
  std::vector<SpacedPoint<D>> halo;     ///< neighbour and fixed seeds that can conflict
  std::vector<SpacedPoint<D>> accepted; ///< the tile's seeds by region (see TileSeeds), then kept
  std::array<std::uint32_t, kTileRegions<D> + 1> acceptedRegions{};  ///< TileSeeds::regionStart of accepted
  std::vector<SpacedPoint<D>> inAcceptanceOrder;  ///< accepted before it is put in region order
  std::vector<std::uint8_t> regionOf;             ///< of inAcceptanceOrder[i]
  // Lattice tiles (see TileFilter::filterLattice):
  std::vector<std::uint32_t> cellOf;          ///< the stratified cell of drawn[i]
  std::vector<std::uint32_t> order;           ///< drawn's indices in priority order
  std::vector<std::uint8_t> chosen;           ///< graded tiles: whether the candidate of this id (selectGreedily) was accepted
  std::vector<std::uint32_t> pushable;        ///< the gap filling's candidates (TileFilter::fillGaps)
  std::vector<SpacedPoint<D>> blockers;  ///< filterBySeedGrid's gaps: per candidate with one or two blockers, those seeds (2 slots)
  TileSeedGrid<D> ownSeeds;  ///< the gap filling: the selection's seeds and the gaps'
  CandidateLattice<D> cells;                  ///< the tile's candidates by cell
  CandidateBuckets<D> buckets;                ///< graded tiles: the candidates by class of g and bucket
  std::vector<std::uint32_t> latticeOffsets;  ///< per stratified cell of a leaf: its offset from the leaf's first
  TileSeedGrid<D> seeds;
  SeedPool<D> pool;                     ///< in memory: the seeds of the worker's tiles, until the merge

  /// The view of a copy of accepted (its regions too).
  TileSeeds<D> acceptedAt(const SpacedPoint<D>* copy) const { return {copy, accepted.size(), acceptedRegions}; }
};

/// The oversampling and the greedy filter of one tile at a time. A tile's seeds depend only on
/// its own leaves, the fixed seeds and the seeds of its neighbours of lower colour: any schedule
/// that filters a tile after those neighbours gives the same seeds.
template <int D>
class TileFilter {
 public:
  /// @param rootSide the tree's root side (octreeRootSide)
  /// @param tileLevel the tree level of the tiles (see planTiles)
  /// @param strikeSelection whether tiles select by strike-out (filterLattice, filterGraded) or
  ///        by the seed grid (filterBySeedGrid)
  /// @param gapFilling how tiles where g varies fill gaps (fillGaps)
  TileFilter(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale, int oversampling,
             double rootSide, std::uint64_t seed, const FixedSeeds<D>& fixed, int tileLevel, bool strikeSelection,
             GapFilling gapFilling)
      : domain_(domain), field_(field), scale_(scale), oversampling_(oversampling),
        rootSide_(rootSide), seedHash_(mix64(seed)), fixed_(fixed),
        tileLevel_(tileLevel), strikeSelection_(strikeSelection), gapFilling_(gapFilling) {
    cellsPerLeaf_ = cellsPerLeaf<D>(oversampling);
    fixedByTile_ = CodeIndex(fixed.points.size(), tileCodes(), [&](std::size_t i) { return tileOf(fixed.points[i]); });
  }

  /// @brief The tiles of leaves (sorted in Morton order, e.g. a tree's or a block's): the runs of
  /// leaves under one node of the tile level, in Morton order.
  /// @throw LimitError if a tile would hold 2^31 candidates or more (their ids, and those of its
  ///        seeds and halo, keep the top bit for kHaloStriker and kTwoBlockers)
  std::vector<Tile> tilesOf(const OctreeLeaves& leaves) const {
    std::vector<Tile> tiles;
    const int tileShift = D * (kMaxTreeLevel - tileLevel_);
    for (std::size_t i = 0; i < leaves.size(); ++i) {
      const std::uint64_t code = leaves[i].code >> tileShift;
      if (tiles.empty() || tiles.back().code != code) {
        if (!tiles.empty()) tiles.back().leafEnd = i;
        tiles.push_back({code, i, i, colourOf(code)});
      }
    }
    if (!tiles.empty()) tiles.back().leafEnd = leaves.size();
    for (const Tile& t : tiles)
      if (double(t.leafEnd - t.leafBegin) * cellsPerLeaf_ >= 2147483648.0)
        throw LimitError("a filter tile holds " + formatCount(double(t.leafEnd - t.leafBegin) * cellsPerLeaf_) +
                         " candidates, more than 2^31; the spacing varies too much for one tile");
    return tiles;
  }

  /// The range of the tiles' codes: 2^(D tile level).
  std::uint64_t tileCodes() const { return std::uint64_t{1} << (D * tileLevel_); }

  /// The parity class of the tile with this code: tiles of one colour are filtered independently.
  static int colourOf(std::uint64_t code) { return parityClass<D>(code); }

  /// @brief Filter a tile: its seeds, in the order it accepted them, are left in scratch.accepted.
  /// @param tile one of tilesOf(tree.leaves())
  /// @param tree the tree (or block) holding the tile's leaves
  /// @param seedsOf seedsOf(code) -> const TileSeeds<D>*: the seeds of the tile with this code of
  ///        lower colour than tile's, or nullptr when that tile has no leaves
  template <class SeedsOf>
  TileWork filter(const Tile& tile, const BalancedOctree<D>& tree, const SeedsOf& seedsOf,
                  FilterScratch<D>& scratch) const {
    TileWork work;
    auto t0 = std::chrono::steady_clock::now();
    const ICoord<D> tc = mortonDecode<D>(tile.code);
    const AABB<D> tileBox = tree.nodeBox(tileLevel_, tc);
    const Interval g = field_.bounds(tileBox);
    const double gTop = scale_ * g.hi;
    // A constant field has tight bounds: then no candidate needs field.value().
    const double constantG = g.lo == g.hi ? scale_ * g.lo : 0;
    const std::optional<Lattice> lattice = strikeSelection_ && constantG > 0
                                               ? latticeOf(tile, tree, tc, tileBox, constantG, scratch)
                                               : std::nullopt;
    // The reference selection's seed grid (the strike-out's, of the halo, is the gap filling's).
    if (!strikeSelection_) scratch.seeds.reset(gTop);
    work.cells = drawCandidates(tile, tree, constantG, gTop, scale_ * g.lo, lattice ? &*lattice : nullptr, scratch);
    work.candidates = scratch.drawn.size();
    work.lattice = lattice.has_value();
    const bool fillsGaps = gapFilling_ != GapFilling::Off && constantG == 0;
    if (lattice)
      filterLattice(tile, tileBox, gTop, seedsOf, scratch, work, t0);
    else if (strikeSelection_)
      filterGraded(tile, tileBox, gTop, seedsOf, scratch, work, t0);
    else
      filterBySeedGrid(tile, tileBox, gTop, seedsOf, scratch, work, t0);
    if (fillsGaps) {
      const auto t3 = std::chrono::steady_clock::now();
      work.gapSeeds = fillGaps(tileBox, scale_ * g.lo, gTop, scratch);
      work.secondsGaps = secondsSince(t3);
    }
    inRegionOrder(tileBox, scratch);
    return work;
  }

 private:
  /// A tile of one g whose leaves are all of one level: its stratified cells form a lattice of
  /// side^D cells, one candidate at most in each (scratch.cells).
  struct Lattice {
    int leafLevel;
    ICoord<D> firstLeaf;  ///< the tile's first leaf coordinates at leafLevel
  };

  /// The tile's lattice when all its leaves have one level (g is constant over it); nullopt else.
  /// Lays out scratch's cells for it.
  std::optional<Lattice> latticeOf(const Tile& tile, const BalancedOctree<D>& tree, const ICoord<D>& tc,
                                   const AABB<D>& tileBox, double g, FilterScratch<D>& scratch) const {
    const auto& leaves = tree.leaves();
    const int level = int(leaves[tile.leafBegin].level);
    for (std::size_t li = tile.leafBegin + 1; li < tile.leafEnd; ++li)
      if (int(leaves[li].level) != level) return std::nullopt;
    Lattice l;
    l.leafLevel = level;
    const int leavesPerAxis = 1 << (level - tileLevel_);
    const int side = leavesPerAxis * oversampling_;
    for (int k = 0; k < D; ++k) l.firstLeaf[k] = tc[k] * std::uint32_t(leavesPerAxis);
    // Leaves much smaller than g (refined for another reason) would make every scan long.
    const double cell = (tileBox.hi[0] - tileBox.lo[0]) / double(side);
    if (CandidateLattice<D>::reachOf(g, 1 / cell) > CandidateLattice<D>::kMaxReach) return std::nullopt;
    scratch.cells.reset(tileBox.lo, cell, side, g);
    // Stratified cell j of a leaf: its offset in the lattice from its digits, as drawCandidates
    // numbers the cells.
    scratch.latticeOffsets.resize(std::size_t(cellsPerLeaf_));
    std::array<int, D> full;
    full.fill(oversampling_);
    forEachCell<D>(full, [&](int j, const std::array<int, D>& digit) {
      std::size_t offset = 0;
      for (int k = 0; k < D; ++k) offset += std::size_t(digit[k]) * scratch.cells.stride(k);
      scratch.latticeOffsets[std::size_t(j)] = std::uint32_t(offset);
    });
    return l;
  }

  /// The first cell of a leaf of the lattice's level in scratch.cells.
  std::uint32_t leafCell(const Lattice& l, const OctreeLeaf& leaf, const CandidateLattice<D>& cells) const {
    const ICoord<D> c = mortonDecode<D>(leaf.code >> (D * (kMaxTreeLevel - l.leafLevel)));
    std::size_t index = 0;
    for (int k = 0; k < D; ++k) index += std::size_t(c[k] - l.firstLeaf[k]) * std::size_t(oversampling_) * cells.stride(k);
    return std::uint32_t(index);
  }

  /// @brief The greedy selection of a tile, timed: prepare() (a layout of the candidates), the
  /// candidates in priority order as ids (idOf(i) for candidate i of scratch.drawn, in
  /// scratch.order), halo(seeds) (the fixed seeds and the neighbours' that can conflict with a
  /// candidate), and each candidate id in order for which free(id) holds is accepted
  /// (candidateAt(id) appended to scratch.accepted), then accept(id). The three selections below
  /// differ only in those steps; all make the same test (conflictDistance2 / conflictRadius2)
  /// in the same order, hence the same seeds to the bit.
  template <class SeedsOf, class Prepare, class IdOf, class CandidateAt, class Halo, class Free, class Accept>
  void selectGreedily(const Tile& tile, const AABB<D>& tileBox, double haloWidth, const SeedsOf& seedsOf,
                      FilterScratch<D>& scratch, TileWork& work, std::chrono::steady_clock::time_point t0,
                      const Prepare& prepare, const IdOf& idOf, const CandidateAt& candidateAt, const Halo& halo,
                      const Free& free, const Accept& accept) const {
    prepare();
    scratch.order.resize(scratch.drawn.size());
    inPriorityOrder(scratch, [&](std::size_t place, std::size_t i) { scratch.order[place] = idOf(std::uint32_t(i)); });
    auto t1 = std::chrono::steady_clock::now();
    work.secondsCandidates = std::chrono::duration<double>(t1 - t0).count();

    gatherHalo(tile, tileBox, haloWidth, seedsOf, scratch.halo);
    halo(scratch.halo);
    work.haloSeeds = scratch.halo.size();
    auto t2 = std::chrono::steady_clock::now();
    work.secondsHalo = std::chrono::duration<double>(t2 - t1).count();

    scratch.accepted.clear();
    for (const std::uint32_t id : scratch.order) {
      if (!free(id)) continue;
      scratch.accepted.push_back(candidateAt(id));
      accept(id);
    }
    work.secondsSelect = secondsSince(t2);
  }

  /// @brief A lattice tile, without a seed grid: each seed, fixed, of a neighbour or accepted,
  /// strikes out the candidates it conflicts with in the cells within its reach, and a candidate
  /// still live when its turn comes is accepted. A seed costs a scan of (2R + 1)^D cells at most
  /// (R = 2 at L = 2) instead of a query per candidate (about 13 per seed), most of which find
  /// a conflict only after several cells.
  template <class SeedsOf>
  void filterLattice(const Tile& tile, const AABB<D>& tileBox, double haloWidth, const SeedsOf& seedsOf,
                     FilterScratch<D>& scratch, TileWork& work, std::chrono::steady_clock::time_point t0) const {
    selectGreedily(
        tile, tileBox, haloWidth, seedsOf, scratch, work, t0, [] {}, [](std::uint32_t i) { return i; },
        [&](std::uint32_t i) { return scratch.drawn[i]; },
        [&](const std::vector<SpacedPoint<D>>& halo) {
          for (const SpacedPoint<D>& s : halo) scratch.cells.strikeOut(s, scratch.drawn.data());
        },
        [&](std::uint32_t i) { return scratch.cells.live(scratch.cellOf[i]); },
        [&](std::uint32_t i) { scratch.cells.strikeOut(scratch.drawn[i], scratch.drawn.data()); });
  }

  /// @brief A tile where g varies (or of one g over leaves of several levels): the tile's
  /// candidates in buckets by class of g (scratch.buckets). The halo's seeds (ids with
  /// kHaloStriker) and then each accepted seed strike out the candidates they conflict with, and
  /// a candidate still live when its turn comes is accepted. Measured on bench/run's graded
  /// scene, 6 interleaved runs: the selection's thread seconds 0.30 -> 0.20 (the buckets' layout
  /// adds 0.075 to drawing), the filter 0.372-0.386 -> 0.356-0.368 s. The halo's strikes,
  /// instead of a query of a seed grid of the halo by each live candidate, also tell the gap
  /// filling which candidates have one blocker among all seeds (fillGaps): on the graded scene
  /// with sizes halved, 6 interleaved runs, thread seconds halo 0.057 -> 0.147, selection
  /// 0.495 -> 0.353, gap filling 0.431 -> 0.288; the process 1.189 -> 1.086 s.
  template <class SeedsOf>
  void filterGraded(const Tile& tile, const AABB<D>& tileBox, double haloWidth, const SeedsOf& seedsOf,
                    FilterScratch<D>& scratch, TileWork& work, std::chrono::steady_clock::time_point t0) const {
    scratch.chosen.assign(scratch.drawn.size(), 0);
    CandidateBuckets<D>& buckets = scratch.buckets;
    selectGreedily(
        tile, tileBox, haloWidth, seedsOf, scratch, work, t0,
        [&] {
          buckets.reset(scratch.drawn.data(), scratch.drawn.size(), haloWidth,
                        gapFilling_ == GapFilling::TwoBlockers, kGapDepth);
        },
        [&](std::uint32_t i) { return buckets.slotOf(i); }, [&](std::uint32_t slot) { return buckets.at(slot); },
        [&](const std::vector<SpacedPoint<D>>& halo) {
          for (std::uint32_t i = 0; i < halo.size(); ++i) buckets.strikeOut(halo[i], kHaloStriker | i);
        },
        [&](std::uint32_t slot) { return buckets.strikeStateAt(slot) == 0; },
        [&](std::uint32_t slot) {
          scratch.chosen[slot] = 1;
          buckets.strikeOut(scratch.accepted.back(), std::uint32_t(scratch.accepted.size() - 1));
        });
  }

  /// @brief The reference selection (PointGenerationOptions::strikeSelection off): every
  /// candidate in priority order queries a seed grid of the halo's seeds and the accepted ones.
  template <class SeedsOf>
  void filterBySeedGrid(const Tile& tile, const AABB<D>& tileBox, double haloWidth, const SeedsOf& seedsOf,
                        FilterScratch<D>& scratch, TileWork& work, std::chrono::steady_clock::time_point t0) const {
    scratch.chosen.assign(scratch.drawn.size(), 0);
    selectGreedily(
        tile, tileBox, haloWidth, seedsOf, scratch, work, t0, [] {}, [](std::uint32_t i) { return i; },
        [&](std::uint32_t i) { return scratch.drawn[i]; },
        [&](const std::vector<SpacedPoint<D>>& halo) { scratch.seeds.layOutWith(halo); },
        [&](std::uint32_t i) { return !scratch.seeds.conflicts(scratch.drawn[i].x, scratch.drawn[i].g); },
        [&](std::uint32_t i) {
          scratch.chosen[i] = 1;
          scratch.seeds.insert(scratch.drawn[i].x, scratch.drawn[i].g);
        });
  }

  /// @brief The gap filling of a tile where g varies, after its selection. A greedy maximal set
  /// is maximal only among the candidates: a gap (a point no seed conflicts with) can remain where
  /// every candidate near it fell in some seed's disk, and its Delaunay tets have a circumradius
  /// near g and an edge near the smaller g around (bench/run's graded scene: radius-edge p99
  /// 1.066, max 1.35-1.39). Each candidate x, in priority order, that exactly one seed
  /// conflicts with (of the selection's and the halo's together), and that lies no
  /// deeper in that seed q's disk than kGapDepth of the conflict distance min(g(x), g(q)), is
  /// pushed along q -> x to just beyond that distance; the point is a seed if it lies in the
  /// tile and the domain and no seed (the gap filling's too) conflicts with it at its own g.
  /// The seeds stay well spaced (the same test) and the candidates' guarantee of coverage holds
  /// (every candidate still is a seed or conflicts with one). The points stay in the tile, so
  /// tiles of one colour stay independent: the same seeds for any thread count.
  /// Measured (bench/run's graded scene, seeds 1, 2, 3): 9.9% more seeds, radius-edge p99
  /// 1.074 -> 1.045, max 1.461 / 1.501 / 1.537 -> 1.347 / 1.355 / 1.348 (with the
  /// stratification of drawCandidates; before both, 1.066 and 1.349 / 1.388 / 1.320). A
  /// maximal set under the min(g(p), g(q)) rule can still have a radius-edge ratio up to about
  /// 1 / (1 - alpha_g): an empty ball of radius R < g(c) (its centre c conflicts with a vertex
  /// of larger g) whose other vertices lie at R where g is alpha_g R smaller; the worst tets
  /// left are of that kind (R 0.0179, edge 0.0132, g 0.018 at the centre, alpha_g 0.3).
  /// Either selection counts the blockers among the halo's seeds and the selection's (the
  /// buckets' strikes, or for filterBySeedGrid its seed grid, which holds both), before any
  /// gap's seed. (Counting the halo's only where no seed of the selection conflicts, as before, pushed
  /// 1.13 of the 2.61 million candidates pushed on the graded scene with sizes halved: one
  /// blocker of the selection and some of the halo. They gave 2154 of its 123,433 gap seeds.)
  /// @param gLow, gTop bounds of g over the tile
  /// @return the seeds added (appended to scratch.accepted)
  std::uint64_t fillGaps(const AABB<D>& tileBox, double gLow, double gTop, FilterScratch<D>& scratch) const {
    // ownSeeds, the one grid the moved points query in either selection: the halo's seeds, the
    // selection's, then the gaps' (announced a hair below the tile's lower bound of g, for a
    // value rounded below its bound: a seed of a class not announced would be refused). Measured
    // on bench/run's graded scene, 5 interleaved runs: the gap filling's thread seconds 0.142 ->
    // 0.130 against a second grid of the halo's; the same seeds.
    scratch.ownSeeds.reset(gTop);
    scratch.ownSeeds.announce(tileBox, gLow * (1 - 1e-9), gTop, scratch.accepted.size());
    scratch.ownSeeds.layOutWith(scratch.halo);
    for (const SpacedPoint<D>& s : scratch.accepted) scratch.ownSeeds.insert(s.x, s.g);
    const bool twoBlockers = gapFilling_ == GapFilling::TwoBlockers;
    if (!strikeSelection_) {
      // The candidates with one or two blockers among the halo's and the selection's seeds (its
      // grid holds both; the gaps' go into ownSeeds), in no blocker's disk deep (deepIn).
      scratch.blockers.resize(2 * scratch.drawn.size());
      scratch.pushable.clear();
      for (const std::uint32_t i : scratch.order) {
        if (scratch.chosen[i]) continue;
        const SpacedPoint<D>& x = scratch.drawn[i];
        SpacedPoint<D>* found = &scratch.blockers[2 * i];
        const int blockers = scratch.seeds.collectConflicts(x.x, x.g, found, 2);
        if (!(blockers == 1 || (blockers == 2 && twoBlockers))) continue;
        if (deepIn(found[0], x) || (blockers == 2 && deepIn(found[1], x))) continue;
        scratch.pushable.push_back(i | (blockers == 2 ? kTwoBlockers : 0));
      }
      const std::size_t selected = scratch.accepted.size();
      return pushIntoGaps(
          tileBox, scratch, scratch.pushable, [&](std::uint32_t i) { return scratch.drawn[i]; },
          [&](std::uint32_t i) { return scratch.blockers[2 * i]; },
          [&](std::uint32_t i) { return std::array<SpacedPoint<D>, 2>{scratch.blockers[2 * i], scratch.blockers[2 * i + 1]}; },
          [&](std::uint32_t entry) {
            const SpacedPoint<D>& c = scratch.drawn[entry & ~kTwoBlockers];
            for (std::size_t k = selected; k < scratch.accepted.size(); ++k)
              if (inConflict(scratch.accepted[k], c.x, c.g)) return true;
            return false;
          },
          [](const SpacedPoint<D>&) {});
    }
    CandidateBuckets<D>& buckets = scratch.buckets;
    // The candidates struck once (or twice), none of the strikes deep, and not chosen (a
    // candidate never struck was chosen), in order, gathered without a branch (the branch's
    // misses cost more than the gathering).
    scratch.pushable.resize(scratch.order.size());
    std::size_t pushable = 0;
    // States (count | deep bit) 1 and, with two blockers, 2.
    const unsigned mostBlockers = twoBlockers ? 2 : 1;
    for (const std::uint32_t slot : scratch.order) {
      const unsigned state = buckets.strikeStateAt(slot);
      scratch.pushable[pushable] = slot | (state == 2 ? kTwoBlockers : 0);
      pushable += (state - 1 < mostBlockers) & !scratch.chosen[slot];
    }
    scratch.pushable.resize(pushable);
    const auto seedOf = [&](std::uint32_t striker) {
      return striker & kHaloStriker ? scratch.halo[striker & ~kHaloStriker] : scratch.accepted[striker];
    };
    // A gap's seed strikes out the candidates in its disk (its id unused: no gap filling follows),
    // which then count one strike more than when they were gathered (see pushIntoGaps).
    return pushIntoGaps(
        tileBox, scratch, scratch.pushable, [&](std::uint32_t slot) { return buckets.at(slot); },
        [&](std::uint32_t slot) { return seedOf(buckets.strikerAt(slot)); },
        [&](std::uint32_t slot) {
          return std::array<SpacedPoint<D>, 2>{seedOf(buckets.strikerAt(slot)), seedOf(buckets.secondStrikerAt(slot))};
        },
        [&](std::uint32_t entry) {
          return buckets.strikesAt(entry & ~kTwoBlockers) != (entry & kTwoBlockers ? 2 : 1);
        },
        [&](const SpacedPoint<D>& gapSeed) { buckets.strikeOut(gapSeed, 0); });
  }

  /// @brief fillGaps' moves, each candidate in priority order: out of the disk of its one blocker
  /// along blocker -> candidate, or out of the disks of its two blockers (moveOutOfDisks).
  /// @param ids the candidates with one or two blockers among the halo's and the selection's
  ///        seeds, deep in neither's disk (deepIn), in order (the selection's ids: see
  ///        selectGreedily; kTwoBlockers set for two)
  /// @param candidateAt candidateAt(id) -> SpacedPoint<D>: the candidate
  /// @param blockerOf blockerOf(id) -> SpacedPoint<D>: the blocker of a candidate with one
  /// @param twoBlockersOf twoBlockersOf(id) -> std::array<SpacedPoint<D>, 2>: the blockers of a
  ///        candidate with two (in any order)
  /// @param inGapSeedsDisk inGapSeedsDisk(entry) -> bool: whether the entry's candidate
  ///        conflicts with a seed added here before it (with two blockers, such candidates
  ///        are not moved)
  /// @param onAdded onAdded(seed): with two blockers, called with each seed added, before the
  ///        next entry
  /// @return the seeds added (appended to scratch.accepted and inserted in scratch.ownSeeds)
  template <class CandidateAt, class BlockerOf, class TwoBlockersOf, class InGapSeedsDisk, class Added>
  std::uint64_t pushIntoGaps(const AABB<D>& tileBox, FilterScratch<D>& scratch,
                             const std::vector<std::uint32_t>& ids, const CandidateAt& candidateAt,
                             const BlockerOf& blockerOf, const TwoBlockersOf& twoBlockersOf,
                             const InGapSeedsDisk& inGapSeedsDisk, const Added& onAdded) const {
    std::uint64_t added = 0;
    // With two blockers, a candidate in the disk of a gap's seed is not moved: it would mostly
    // land in that disk or next to it (measured on bench/run's graded scene with sizes halved,
    // 5 interleaved runs, medians: the gap filling's thread seconds 0.699 -> 0.600, the process
    // 1.307 -> 1.238 s, 171,187 -> 168,707 gap seeds; with one blocker, 0.257 -> 0.266 for 1.2%
    // fewer gap seeds: the strikes cost more than the moves they save).
    const bool skipsCovered = gapFilling_ == GapFilling::TwoBlockers;
    for (const std::uint32_t entry : ids) {
      if (skipsCovered && added > 0 && inGapSeedsDisk(entry)) continue;
      const std::uint32_t id = entry & ~kTwoBlockers;
      const SpacedPoint<D> c = candidateAt(id);
      Vec<D> y;
      if (entry & kTwoBlockers) {
        if (!moveOutOfDisks(c, twoBlockersOf(id), y)) continue;
      } else {
        const SpacedPoint<D> q = blockerOf(id);
        const Vec<D> away = c.x - q.x;
        const double length = norm(away);
        if (!(length > 0)) continue;
        y = ontoDiskBorder(q.x, std::min(c.g, q.g), away, length);
      }
      if (!tileBox.contains(y)) continue;
      // One query at g(y): a first one at a lower bound of g(y) from the tile's Lipschitz
      // constant, before evaluating g, cost more than it saved (bench/run's graded scene, 7
      // interleaved runs: the gap filling's thread seconds 0.123 -> 0.103 without it, the same
      // seeds; 164k of its 271k queries found a conflict, the rest were made twice).
      if (!domain_.contains(y)) continue;
      const double gy = scale_ * field_.value(y);
      if (scratch.ownSeeds.conflicts(y, gy)) continue;
      scratch.ownSeeds.insert(y, gy);
      scratch.accepted.push_back({y, gy});
      if (skipsCovered) onAdded(scratch.accepted.back());
      ++added;
    }
    return added;
  }

  /// The point at `away` (of this length) from a disk's centre, moved radially onto the disk's
  /// border, a hair outside (kGapPush): the one move of both gap fillings.
  static Vec<D> ontoDiskBorder(const Vec<D>& centre, double radius, const Vec<D>& away, double length) {
    return centre + (radius * (1 + kGapPush) / length) * away;
  }

  /// Whether candidate c lies deeper than kGapDepth of the conflict distance in seed q's disk
  /// (the gap filling does not move it): the buckets' test of a deep strike
  /// (CandidateBuckets::deepAt), to the bit.
  static bool deepIn(const SpacedPoint<D>& q, const SpacedPoint<D>& c) {
    return conflictDistance2(q.x, c.x) < conflictRadius2(q.g, c.g) * (kGapDepth * kGapDepth);
  }

  /// @brief A point y near candidate c outside the conflict disks of both blockers (radius
  /// min(g(c), g(q)), a hair more): c projected onto the border of each disk it is in, in turn,
  /// for up to kProjectionRounds rounds, the blockers taken in a fixed order of theirs (the
  /// same y from either selection). Fails where the rounds do not leave both disks or y ends
  /// farther than kTwoBlockersMove g(c) from c.
  static bool moveOutOfDisks(const SpacedPoint<D>& c, std::array<SpacedPoint<D>, 2> blockers, Vec<D>& y) {
    std::array<double, 2> radius{std::min(c.g, blockers[0].g), std::min(c.g, blockers[1].g)};
    if (std::tie(blockers[1].x.c, blockers[1].g) < std::tie(blockers[0].x.c, blockers[0].g)) {
      std::swap(blockers[0], blockers[1]);
      std::swap(radius[0], radius[1]);
    }
    y = c.x;
    for (int round = 0; round < kProjectionRounds; ++round) {
      bool moved = false;
      for (int k = 0; k < 2; ++k) {
        const Vec<D> away = y - blockers[k].x;
        const double length2 = squaredNorm(away);
        // Left alone if outside or on the border (a hair inside it, for the rounding of a point
        // just projected there).
        if (length2 >= radius[k] * radius[k] * (1 + kGapPush)) continue;
        if (!(length2 > 0)) return false;
        y = ontoDiskBorder(blockers[k].x, radius[k], away, std::sqrt(length2));
        moved = true;
      }
      if (!moved) return squaredNorm(y - c.x) <= kTwoBlockersMove * kTwoBlockersMove * c.g * c.g;
    }
    return false;
  }

  /// One uniform candidate per stratified cell of each leaf, kept if inside the domain; for
  /// filterBySeedGrid, the leaf's box is announced to the seed grid with the range of g of its
  /// candidates. Counts the candidates per priority bucket on the way (about one bucket per
  /// candidate). Returns the cells drawn.
  std::uint64_t drawCandidates(const Tile& tile, const BalancedOctree<D>& tree, double constantG, double gTop, double gLow,
                      const Lattice* lattice, FilterScratch<D>& scratch) const {
    // Graded tiles: the priority is the key of kSpacingOrder, quantized to kPriorityBits over its
    // range in the tile.
    const double order = constantG == 0 ? kSpacingOrder : 0;
    const double topLog = approximateLog2(gTop);
    const double keyRange = 1 + order * std::max(0.0, topLog - approximateLog2(std::max(gLow, gTop * 1e-6))) + 1e-9;
    const double keyScale = double(1u << kPriorityBits) / keyRange;
    const std::size_t most = (tile.leafEnd - tile.leafBegin) * std::size_t(cellsPerLeaf_);
    scratch.drawn.resize(most);
    scratch.priority.resize(most);
    if (lattice) scratch.cellOf.resize(most);
    scratch.bucketBits = 1;
    while (scratch.bucketBits < kPriorityBits && (std::size_t{1} << scratch.bucketBits) < most) ++scratch.bucketBits;
    const int shift = kPriorityBits - scratch.bucketBits;
    scratch.bucketStart.assign((std::size_t{1} << scratch.bucketBits) + 1, 0);
    std::uint32_t* count = scratch.bucketStart.data() + 1;
    scratch.corners.resize(std::size_t(cellsPerLeaf_));
    scratch.leafPoints.resize(std::size_t(cellsPerLeaf_));
    scratch.leafCells.resize(std::size_t(cellsPerLeaf_));
    scratch.leafHashes.resize(std::size_t(cellsPerLeaf_));
    scratch.leafValues.resize(std::size_t(cellsPerLeaf_));
    std::size_t n = 0;
    std::uint64_t drawnCells = 0;
    const auto& leaves = tree.leaves();
    for (std::size_t li = tile.leafBegin; li < tile.leafEnd; ++li) {
      const OctreeLeaf& leaf = leaves[li];
      const AABB<D> box = tree.leafBox(leaf);
      const double side = box.hi[0] - box.lo[0];
      const std::uint64_t leafHash =
          mix64(seedHash_ ^ nodeKey<D>(leaf.level, leaf.code >> (D * (kMaxTreeLevel - leaf.level))));
      // Where the field's bounds are tight over the leaf (a constant term decides the min), g
      // is known without evaluating it at each candidate.
      double leafG = constantG;
      const SpacingField<D>* leafField = &field_;  // the part of the formula that decides g in the leaf
      std::array<int, D> cellsPerAxis;
      cellsPerAxis.fill(oversampling_);
      if (leafG == 0) {
        const FieldOverBox<D> over = field_.overBox(box);
        if (over.bounds.lo == over.bounds.hi)
          leafG = scale_ * over.bounds.lo;
        else
          cellsPerAxis = stratifiedCells<D>(side, scale_ * over.bounds.lo, oversampling_, int(leafHash % D));
        leafField = over.field;
      }
      std::array<double, D> cell, unit;
      for (int k = 0; k < D; ++k) {
        cell[k] = side / cellsPerAxis[k];
        unit[k] = cell[k] * kAxisUnit;
      }
      // A cell's lower corner, plus half a hash step (candidates at the centres of the
      // 2^kBitsPerAxis steps per axis).
      const int cells = forEachCell<D>(cellsPerAxis, [&](int j, const std::array<int, D>& digit) {
        for (int k = 0; k < D; ++k) scratch.corners[j][k] = box.lo[k] + cell[k] * (digit[k] + 0.5 * kAxisUnit);
      });
      drawnCells += std::uint64_t(cells);
      const std::size_t first = n;
      const std::uint32_t firstCell = lattice ? leafCell(*lattice, leaf, scratch.cells) : 0;
      double gLo = leafG, gHi = leafG;
      // One hash per cell: the D coordinates in the cell (kBitsPerAxis bits each) and the
      // priority (the top kPriorityBits).
      const auto positionAt = [&](int j, std::uint64_t h, Vec<D>& x) {
        for (int k = 0; k < D; ++k)
          x[k] = scratch.corners[j][k] + unit[k] * double(std::int64_t((h >> (kBitsPerAxis * k)) & kAxisMask));
      };
      // Candidate n, of cell j, at scratch.drawn[n].x already.
      const auto keep = [&](int j, std::uint64_t h, double gx) {
        std::uint32_t priority = std::uint32_t(h >> (64 - kPriorityBits));
        if (order > 0) {
          const double u = double(priority) / double(1u << kPriorityBits);
          const double key = u + order * std::max(0.0, topLog - approximateLog2(gx));
          priority = std::uint32_t(std::min(key * keyScale, double((1u << kPriorityBits) - 1)));
        }
        scratch.drawn[n].g = gx;
        scratch.priority[n] = priority;
        if (lattice) {
          const std::uint32_t cell = firstCell + scratch.latticeOffsets[std::size_t(j)];
          scratch.cellOf[n] = cell;
          scratch.cells.place(cell, scratch.drawn[n].x, std::uint32_t(n));
        }
        ++count[priority >> shift];
        ++n;
      };
      if (leafG != 0) {
        for (int j = 0; j < cells; ++j) {
          const std::uint64_t h = mix64(leafHash + std::uint64_t(j));
          // Written in place (kept only if inside): a copy would reload x whole from its
          // coordinates' separate stores, a stalled store forwarding (measured: a tenth of
          // drawing).
          positionAt(j, h, scratch.drawn[n].x);
          if (!leaf.inside && !domain_.contains(scratch.drawn[n].x)) continue;
          keep(j, h, leafG);
        }
      } else {
        // A graded leaf: its candidates inside the domain, then their g in one values() call
        // (measured on bench/run's graded scene with sizes halved, 8 interleaved runs: drawing
        // 0.829 -> 0.757 thread seconds, the process 1.239 -> 1.206 s, against a value() call
        // per candidate; leaves of one g keep the single pass: two passes made the 10^6 cube's
        // drawing 15% slower).
        std::size_t inside = 0;
        for (int j = 0; j < cells; ++j) {
          const std::uint64_t h = mix64(leafHash + std::uint64_t(j));
          Vec<D>& x = scratch.leafPoints[inside];
          positionAt(j, h, x);
          if (!leaf.inside && !domain_.contains(x)) continue;
          scratch.leafCells[inside] = j;
          scratch.leafHashes[inside++] = h;
        }
        leafField->values(scratch.leafPoints.data(), inside, scratch.leafValues.data());
        for (std::size_t i = 0; i < inside; ++i) {
          const double gx = scale_ * scratch.leafValues[i];
          gLo = n == first ? gx : std::min(gLo, gx);
          gHi = std::max(gHi, gx);
          scratch.drawn[n].x = scratch.leafPoints[i];
          keep(scratch.leafCells[i], scratch.leafHashes[i], gx);
        }
      }
      // The reference selection inserts candidates in its grid: announce them.
      if (n > first && !strikeSelection_) scratch.seeds.announce(box, gLo, gHi, n - first);
    }
    scratch.drawn.resize(n);
    scratch.priority.resize(n);
    if (lattice) scratch.cellOf.resize(n);
    return drawnCells;
  }

  /// The candidates in priority order: a counting sort on the priorities, ties in generation
  /// order (a random order fixed by the seed; a tile rarely has more than 2^16 candidates).
  /// place(p, i) puts candidate i (of scratch.drawn) at place p.
  template <class Place>
  static void inPriorityOrder(FilterScratch<D>& scratch, const Place& place) {
    auto& start = scratch.bucketStart;
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    const int shift = kPriorityBits - scratch.bucketBits;
    for (std::size_t i = 0; i < scratch.drawn.size(); ++i) place(start[scratch.priority[i] >> shift]++, i);
  }

  /// @brief Put scratch.accepted in region order (see TileSeeds), each region's seeds in
  /// acceptance order, and set scratch.acceptedRegions.
  static void inRegionOrder(const AABB<D>& tileBox, FilterScratch<D>& scratch) {
    auto& regions = scratch.acceptedRegions;
    regions.fill(0);
    const std::size_t n = scratch.accepted.size();
    scratch.regionOf.resize(n);
    const double thirds = 3 / (tileBox.hi[0] - tileBox.lo[0]);
    for (std::size_t i = 0; i < n; ++i) {
      std::array<int, D> slab;
      for (int k = 0; k < D; ++k) slab[k] = std::clamp(int((scratch.accepted[i].x[k] - tileBox.lo[k]) * thirds), 0, 2);
      const int region = tileRegion<D>(slab);
      scratch.regionOf[i] = std::uint8_t(region);
      ++regions[std::size_t(region) + 1];
    }
    for (int r = 0; r < kTileRegions<D>; ++r) regions[std::size_t(r) + 1] += regions[std::size_t(r)];
    scratch.inAcceptanceOrder.swap(scratch.accepted);
    scratch.accepted.resize(n);
    std::array<std::uint32_t, kTileRegions<D>> next;
    std::copy(regions.begin(), regions.end() - 1, next.begin());
    for (std::size_t i = 0; i < n; ++i) scratch.accepted[next[scratch.regionOf[i]]++] = scratch.inAcceptanceOrder[i];
  }

  /// The fixed seeds of the tile and its neighbours, and the seeds of its neighbours of lower
  /// colour, that lie in halo (the tile's box expanded by width).
  template <class SeedsOf>
  void gatherHalo(const Tile& tile, const AABB<D>& tileBox, double width, const SeedsOf& seedsOf,
                  std::vector<SpacedPoint<D>>& out) const {
    const AABB<D> halo = tileBox.expanded(width);
    out.clear();
    // A neighbour below along an axis holds seeds in the halo only in its slabs whose top lies
    // above its top less width (a millionth of a slab of slack for the rounding of a seed's
    // slab); one above, in those whose bottom lies below its bottom plus width.
    const double slabs = 3 * width / (tileBox.hi[0] - tileBox.lo[0]);
    const int firstBelow = std::max(0, int(std::floor(2 - slabs - 1e-6)) + 1);
    const int lastAbove = std::min(2, int(std::ceil(slabs + 1e-6)) - 1);
    forEachAdjacentCell<D>(tileLevel_, tile.code, [&](int step, std::uint64_t code) {
      const auto [first, last] = fixedByTile_.itemsOf(code);
      for (const std::uint32_t* i = first; i != last; ++i)
        if (halo.contains(fixed_.points[*i])) out.push_back({fixed_.points[*i], fixed_.spacing[*i]});
      if (step == kSelfStep<D> || colourOf(code) > tile.colour) return;
      const TileSeeds<D>* neighbour = seedsOf(code);
      if (!neighbour) return;
      // The neighbour's seeds lie in its box, so only the axes where it is offset can leave the
      // halo; appended without a branch (about one seed in five passes, unpredictably).
      std::array<double, D> lo, hi;
      std::array<int, D> slabLo, slabHi;
      for (int k = 0, s = step; k < D; ++k, s /= 3) {
        lo[k] = s % 3 == 0 ? halo.lo[k] : -std::numeric_limits<double>::infinity();
        hi[k] = s % 3 == 2 ? halo.hi[k] : std::numeric_limits<double>::infinity();
        slabLo[k] = s % 3 == 0 ? firstBelow : 0;
        slabHi[k] = s % 3 == 2 ? lastAbove : 2;
      }
      std::array<int, D> slab = slabLo;
      while (true) {
        const int region = tileRegion<D>(slab);
        const SpacedPoint<D>* first = neighbour->data + neighbour->regionStart[std::size_t(region)];
        const SpacedPoint<D>* last = neighbour->data + neighbour->regionStart[std::size_t(region) + 1];
        std::size_t kept = out.size();
        out.resize(kept + std::size_t(last - first));
        for (const SpacedPoint<D>* s = first; s != last; ++s) {
          bool in = true;
          for (int k = 0; k < D; ++k) in &= (s->x[k] >= lo[k]) & (s->x[k] <= hi[k]);
          out[kept] = *s;
          kept += in;
        }
        out.resize(kept);
        int k = 0;
        for (; k < D && slab[k] == slabHi[k]; ++k) slab[k] = slabLo[k];
        if (k >= D) return;
        ++slab[k];
      }
    });
  }

  /// The tile holding x (also tiles without leaves; points outside the root go to its border).
  std::uint64_t tileOf(const Vec<D>& x) const {
    const AABB<D> bounds = domain_.bounds();
    const double side = rootSide_ / double(std::uint64_t{1} << tileLevel_);
    const long last = (long(1) << tileLevel_) - 1;
    ICoord<D> c;
    for (int k = 0; k < D; ++k)
      c[k] = std::uint32_t(std::clamp(long(std::floor((x[k] - bounds.lo[k]) / side)), 0L, last));
    return mortonEncode<D>(c);
  }

  /// The strikers' ids of the halo's seeds (filterGraded): their index in scratch.halo with
  /// this bit; the selection's seeds strike with their index in scratch.accepted.
  static constexpr std::uint32_t kHaloStriker = std::uint32_t{1} << 31;
  static constexpr int kPriorityBits = 16;
  /// @brief Where g varies over a tile its candidates go mostly by decreasing g: the priority key
  /// is u + kSpacingOrder log2(gTop / g), u uniform in [0, 1), so a candidate precedes all those
  /// whose g is 2^(1/32) times smaller or less. Any fixed order gives a maximal independent set,
  /// so Lemma 5 holds as for the random one; this one leaves fewer gaps where g grows (the
  /// large seeds first, the small ones fill in between). Measured on bench/run's graded scene,
  /// seeds 1, 2, 3: radius-edge p99 1.108, 1.109, 1.108 -> 1.066, 1.066, 1.065 and max 1.382,
  /// 1.473, 1.433 -> 1.349, 1.368, 1.320, with 4% more seeds at the same filter time (the
  /// weight 1: p99 1.091, 2: 1.083, 4: 1.072 and max 1.409, 16: 1.062 and 1.360). Tiles of one g
  /// keep the plain random order. With the leaves aligned on the spacing of most seeds
  /// (octreeRootSide; 12.8 candidates per seed instead of 20.7), seeds 1-7, weights 8 / 16 / 32 /
  /// 64: p99 1.052 / 1.048 / 1.046 / 1.046, max 1.30-1.41 (3 of 7 above 1.35) / 1.32-1.43 (2) /
  /// 1.28-1.38 (2, mean 1.329) / 1.30-1.38 (1, mean 1.338), 242.7k / 243.8k / 244.2k / 244.4k
  /// seeds.
  static constexpr double kSpacingOrder = 32;
  /// How far beyond the conflict distance fillGaps puts a point (relative): enough for the
  /// rounding of y, far below the gaps' widths.
  static constexpr double kGapPush = 1e-6;
  /// fillGaps pushes no candidate deeper in its blocker's disk than this fraction of the conflict
  /// distance: most pushes fail, the deep ones mostly where a shallower one's point already
  /// went. bench/run's graded scene, 3 interleaved runs: 0 / 0.5 / 0.7 / 0.85 give gap filling
  /// 0.273 / 0.215 / 0.179 / 0.134 thread seconds, 251.8k / 251.1k / 249.5k / 245.9k seeds,
  /// radius-edge p99 1.0448 / 1.0448 / 1.0467 / 1.0506 and max (seed 3) 1.348 up to 0.7, 1.537
  /// at 0.85.
  static constexpr double kGapDepth = 0.5;
  /// fillGaps drops a point of two blockers farther than this fraction of g(c) from its candidate c:
  /// the farther, the likelier it lands in a third seed's disk. bench/run's graded scene, seeds 1-7:
  /// no limit / 0.5 / 0.35 give gap filling 0.205 / 0.182 / 0.152 thread seconds, radius-edge max
  /// (seed 4) 1.308 / 1.308 / 1.354, the largest of 0.5's 1.319.
  static constexpr double kTwoBlockersMove = 0.5;
  /// Rounds of moveOutOfDisks' projections.
  static constexpr int kProjectionRounds = 4;
  /// fillGaps' mark of a candidate with two blockers (in its id's top bit: tilesOf keeps ids below 2^31).
  static constexpr std::uint32_t kTwoBlockers = std::uint32_t{1} << 31;
  /// A monotone approximation of log2 (exact at powers of two, within 0.09): the exponent and
  /// the mantissa's fraction.
  static double approximateLog2(double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    const double mantissa = double(bits & ((std::uint64_t{1} << 52) - 1)) / double(std::uint64_t{1} << 52);
    return double(int((bits >> 52) & 0x7ff) - 1023) + mantissa;
  }
  static constexpr int kBitsPerAxis = (64 - kPriorityBits) / D;
  static constexpr double kAxisUnit = 1.0 / double(std::uint64_t{1} << kBitsPerAxis);
  static constexpr std::uint64_t kAxisMask = (std::uint64_t{1} << kBitsPerAxis) - 1;

  const CsgDomain<D>& domain_;
  const SpacingField<D>& field_;
  double scale_;
  int oversampling_;
  double rootSide_;  ///< of the tree (octreeRootSide)
  int cellsPerLeaf_ = 1;
  std::uint64_t seedHash_;
  const FixedSeeds<D>& fixed_;
  int tileLevel_;
  bool strikeSelection_;
  GapFilling gapFilling_;
  CodeIndex fixedByTile_;  ///< the fixed seeds by the code of their tile
};


/// The filter's tiles: their level and the bound of g that decided it.
struct TilePlan {
  int level = 0;
  double maxSpacing = 0;  ///< sound upper bound of g over the root box
};

/// @brief The tile level: nodes no smaller than the largest g (so that same-colour tiles, one
/// tile apart, cannot conflict) and no smaller than any leaf (so a leaf lies in one tile), of
/// about 4096 candidates each (the level nearest that in log scale: 2^(D/2) times more or fewer
/// at most): a tile's candidates and seed grid then stay in the L2 cache (measured: 1.07x faster
/// than 32768, 1.13x than 512; the halo exchange stays cheap), and
/// enough tiles that every colour keeps the workers busy (never depending on the thread count).
/// Both generation modes call it with the same counts, so they cut the same tiles.
/// @param rootSide the tree's root side (octreeRootSide)
/// @param leaves the tree's leaf count (> 0)
/// @param minLeafLevel the level of the tree's largest leaf
/// @param oversampling L, as the tree's
template <int D>
TilePlan planTiles(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale, double rootSide,
                   std::uint64_t leaves, int minLeafLevel, int oversampling) {
  const AABB<D> bounds = domain.bounds();
  const double cells = cellsPerLeaf<D>(oversampling);
  AABB<D> rootBox;
  for (int k = 0; k < D; ++k) {
    rootBox.lo[k] = bounds.lo[k];
    rootBox.hi[k] = bounds.lo[k] + rootSide;
  }
  TilePlan plan;
  plan.maxSpacing = scale * field.bounds(rootBox).hi;
  auto side = [&](int level) { return rootSide / double(std::uint64_t{1} << level); };
  while (plan.level < kMaxTreeLevel && side(plan.level + 1) >= plan.maxSpacing) ++plan.level;
  plan.level = std::min(plan.level, minLeafLevel);
  const double targetTiles = std::max(64.0, double(leaves) * cells / 4096.0);
  plan.level = std::min(plan.level, int(std::lround(std::log2(targetTiles) / D)));
  return plan;
}

}  // namespace wellspaced
