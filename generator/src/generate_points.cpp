#include "wellspaced/generator/generate_points.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "wellspaced/errors.h"
#include "wellspaced/generator/octree.h"
#include "wellspaced/generator/random.h"
#include "format_count.h"
#include "seed_index.h"

namespace wellspaced {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Candidate {
  std::uint64_t priority;
  double g;
};

template <int D>
struct Tile {
  std::uint64_t code = 0;     ///< Morton code at the tile level
  std::size_t leafBegin = 0;  ///< its leaves are a contiguous Morton range
  std::size_t leafEnd = 0;
  std::vector<Vec<D>> seeds;
  std::vector<double> spacing;
};

/// A lower bound of the size of any maximal g-spaced set (a (2 + alpha)-sample with
/// alpha <= sqrt(2) - 1): every ball of radius (2 + sqrt(2) - 1) g holds a point, so a box of
/// volume V that is inside the domain, with g <= h on it, holds at least about V / ball(2.5 h)
/// points. Summed over the boxes of a coarse, fixed subdivision; cheap and made before any work.
template <int D>
double estimatePointsLowerBound(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale) {
  const AABB<D> bounds = domain.bounds();
  const double side = bounds.maxExtent();
  constexpr int kCells = D == 3 ? 16 : 64;
  const double cell = side / kCells;
  const double ballFactor = D == 3 ? 4.0 / 3.0 * M_PI : M_PI;
  double total = 0;
  std::array<int, D> c{};
  while (true) {
    AABB<D> box;
    for (int i = 0; i < D; ++i) {
      box.lo[i] = bounds.lo[i] + cell * c[i];
      box.hi[i] = box.lo[i] + cell;
    }
    if (domain.classify(box) == BoxClass::Inside)
      total += box.volume() / (ballFactor * std::pow(2.5 * scale * field.bounds(box).hi, D));
    int i = 0;
    for (; i < D && ++c[i] == kCells; ++i) c[i] = 0;
    if (i == D) break;
  }
  return total;
}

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

  const double atLeast = estimatePointsLowerBound(domain, field, scale);
  if (atLeast > double(options.maxPoints))
    throw LimitError("the spacing needs at least about " + formatCount(atLeast) + " points, more than the limit " +
                     formatCount(double(options.maxPoints)) + "; coarsen the spacing or raise the point limit");

  // 1. The balanced tree approximating g.
  auto t0 = std::chrono::steady_clock::now();
  report("octree", 0);
  OctreeOptions treeOptions;
  treeOptions.oversampling = L;
  treeOptions.threads = options.threads;
  // Measured: under one leaf per point at L = 2 (about 28 candidates per point); 4 leaves per
  // point is far above what any spacing produces, so this refuses only oversized requests.
  treeOptions.maxLeaves = options.maxPoints * 4;
  const BalancedOctree<D> tree(
      domain, [&](const AABB<D>& box) { return scale * field.bounds(box).lo; }, treeOptions);
  const auto& leaves = tree.leaves();
  stats.octreeLeaves = leaves.size();
  stats.balanceSplits = tree.balanceSplits();
  stats.unresolvedLeaves = tree.unresolvedLeaves();
  stats.octreeDepth = tree.depth();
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
  const AABB<D> rootBox = tree.nodeBox(0, ICoord<D>{});
  const double gMax = scale * field.bounds(rootBox).hi;
  stats.maxSpacing = gMax;
  int tileLevel = 0;
  while (tileLevel < kMaxTreeLevel && tree.side(tileLevel + 1) >= gMax) ++tileLevel;
  int minLeafLevel = kMaxTreeLevel;
  for (const auto& leaf : leaves) minLeafLevel = std::min(minLeafLevel, int(leaf.level));
  tileLevel = std::min(tileLevel, minLeafLevel);
  // Enough leaves per tile that the halo exchange stays a small share of the work, and enough
  // tiles that every colour keeps the workers busy (this never depends on the thread count).
  const double targetTiles = std::max(64.0, double(leaves.size()) / 1024.0);
  tileLevel = std::min(tileLevel, int(std::floor(std::log2(targetTiles) / D)));
  stats.tileLevel = tileLevel;

  std::vector<Tile<D>> tiles;
  const int tileShift = D * (kMaxTreeLevel - tileLevel);
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const std::uint64_t code = leaves[i].code >> tileShift;
    if (tiles.empty() || tiles.back().code != code) {
      if (!tiles.empty()) tiles.back().leafEnd = i;
      tiles.push_back({code, i, i, {}, {}});
    }
  }
  tiles.back().leafEnd = leaves.size();
  stats.tiles = tiles.size();
  auto findTile = [&](std::uint64_t code) -> long {
    auto it = std::lower_bound(tiles.begin(), tiles.end(), code,
                               [](const Tile<D>& t, std::uint64_t c) { return t.code < c; });
    return it != tiles.end() && it->code == code ? long(it - tiles.begin()) : -1;
  };

  // The fixed seeds by tile (also tiles without leaves: their seeds still repel neighbours).
  auto tileOf = [&](const Vec<D>& x) {
    const double side = tree.side(tileLevel);
    const long last = (long(1) << tileLevel) - 1;
    ICoord<D> c;
    for (int i = 0; i < D; ++i)
      c[i] = std::uint32_t(std::clamp(long(std::floor((x[i] - tree.rootLo()[i]) / side)), 0L, last));
    return mortonEncode<D>(c);
  };
  std::vector<std::pair<std::uint64_t, std::uint32_t>> fixedByTile(fixed.points.size());
  for (std::uint32_t i = 0; i < fixed.points.size(); ++i) fixedByTile[i] = {tileOf(fixed.points[i]), i};
  std::sort(fixedByTile.begin(), fixedByTile.end());

  constexpr int kColours = 1 << D;
  std::array<std::vector<std::size_t>, kColours> byColour;
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    const ICoord<D> c = mortonDecode<D>(tiles[t].code);
    int colour = 0;
    for (int i = 0; i < D; ++i) colour |= int(c[i] & 1) << i;
    byColour[colour].push_back(t);
  }

  const std::uint64_t seedHash = mix64(options.seed);
  std::vector<std::uint64_t> candidatesPerTile(tiles.size(), 0);

  auto filterTile = [&](std::size_t t) {
    Tile<D>& tile = tiles[t];
    // Oversampling: one uniform candidate per stratified cell, kept if inside the domain.
    std::vector<Candidate> candidates;
    std::vector<Vec<D>> positions;
    candidates.reserve((tile.leafEnd - tile.leafBegin) * cellsPerLeaf);
    positions.reserve(candidates.capacity());
    for (std::size_t li = tile.leafBegin; li < tile.leafEnd; ++li) {
      const OctreeLeaf& leaf = leaves[li];
      const AABB<D> box = tree.leafBox(leaf);
      const double cell = (box.hi[0] - box.lo[0]) / L;
      const std::uint64_t leafHash = mix64(seedHash ^ nodeKey<D>(leaf.level, leaf.code >> (D * (kMaxTreeLevel - leaf.level))));
      for (int j = 0; j < cellsPerLeaf; ++j) {
        std::uint64_t h = mix64(leafHash + std::uint64_t(j));
        Vec<D> x;
        for (int i = 0, rest = j; i < D; ++i, rest /= L) {
          h = mix64(h);
          x[i] = box.lo[i] + cell * ((rest % L) + unitInterval(h));
        }
        if (!leaf.inside && !domain.contains(x)) continue;
        candidates.push_back({mix64(h ^ 0x5bd1e995u), scale * field.value(x)});
        positions.push_back(x);
      }
    }
    candidatesPerTile[t] = candidates.size();
    // Priority order: the top 40 bits of the candidate's hash, ties broken by generation order
    // (both fixed by the seed), packed into one integer so that the sort moves 8 bytes.
    if (candidates.size() >= (std::size_t{1} << 24))
      throw LimitError("a filter tile holds " + std::to_string(candidates.size()) +
                       " candidates, more than 2^24; the spacing varies too much for one tile");
    std::vector<std::uint64_t> order(candidates.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = (candidates[i].priority & ~std::uint64_t{0xffffff}) | i;
    std::sort(order.begin(), order.end());

    // Seeds of the already filtered neighbour tiles within gMax of this tile.
    LocalSeedIndex<D> index(tree.rootLo(), tree.rootSide());
    const ICoord<D> tc = mortonDecode<D>(tile.code);
    const AABB<D> halo = tree.nodeBox(tileLevel, tc).expanded(gMax);
    for (int offset = 0; offset < (D == 3 ? 27 : 9); ++offset) {
      ICoord<D> n = tc;
      bool valid = true, self = true;
      for (int i = 0, o = offset; i < D; ++i, o /= 3) {
        const long v = long(tc[i]) + (o % 3) - 1;
        valid = valid && v >= 0 && v < (long(1) << tileLevel);
        self = self && (o % 3) == 1;
        n[i] = std::uint32_t(v);
      }
      if (!valid) continue;
      const std::uint64_t code = mortonEncode<D>(n);
      for (auto it = std::lower_bound(fixedByTile.begin(), fixedByTile.end(), std::make_pair(code, 0u));
           it != fixedByTile.end() && it->first == code; ++it)
        if (halo.contains(fixed.points[it->second])) index.insert(fixed.points[it->second], fixed.spacing[it->second]);
      const long nt = self ? -1 : findTile(code);
      if (nt < 0) continue;
      const Tile<D>& other = tiles[nt];
      for (std::size_t s = 0; s < other.seeds.size(); ++s)
        if (halo.contains(other.seeds[s])) index.insert(other.seeds[s], other.spacing[s]);
    }

    // Greedy maximal independent set in priority order.
    for (std::uint64_t key : order) {
      const std::size_t k = key & 0xffffff;
      const Vec<D>& p = positions[k];
      const double g = candidates[k].g;
      if (index.conflicts(p, g)) continue;
      index.insert(p, g);
      tile.seeds.push_back(p);
      tile.spacing.push_back(g);
    }
  };

  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  std::size_t done = 0;
  for (int colour = 0; colour < kColours; ++colour) {
    report("filter", double(done) / double(tiles.size()));
    const auto& list = byColour[colour];
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, list.size(), [&](std::size_t i) { filterTile(list[i]); },
                        tbb::simple_partitioner());
    });
    done += list.size();
  }
  report("filter", 1);

  std::size_t total = 0;
  for (std::size_t t = 0; t < tiles.size(); ++t) {
    total += tiles[t].seeds.size();
    stats.candidates += candidatesPerTile[t];
  }
  stats.fixedPoints = fixed.points.size();
  total += fixed.points.size();
  result.points.reserve(total);
  result.spacing.reserve(total);
  result.points = fixed.points;
  result.spacing = fixed.spacing;
  for (auto& tile : tiles) {
    result.points.insert(result.points.end(), tile.seeds.begin(), tile.seeds.end());
    result.spacing.insert(result.spacing.end(), tile.spacing.begin(), tile.spacing.end());
    std::vector<Vec<D>>().swap(tile.seeds);
    std::vector<double>().swap(tile.spacing);
  }
  stats.points = total;
  stats.secondsFilter = secondsSince(t0);
  return result;
}

template PointGenerationResult<2> generateWellSpacedPoints<2>(const CsgDomain<2>&, const SpacingField<2>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<2>&);
template PointGenerationResult<3> generateWellSpacedPoints<3>(const CsgDomain<3>&, const SpacingField<3>&, double,
                                                              const PointGenerationOptions&, const FixedSeeds<3>&);

}  // namespace wellspaced
