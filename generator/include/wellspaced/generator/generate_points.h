/// @file generate_points.h
/// @brief The paper's Well-Spaced-Point-Generation: a balanced octree approximating g,
///        stratified oversampling (a 1-sample by construction), and a maximal independent set of
///        the conflict graph ||p - q|| < min(g(p), g(q)): a g-spaced (2 + alpha_g)-sample.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/huge_pages.h"

namespace wellspaced {

/// Called between units of work with the phase name and the fraction done in [0, 1].
using ProgressFn = std::function<void(const std::string& phase, double fraction)>;

/// @brief The gap filling of tiles where g varies, after their greedy selection: a candidate
/// that one seed (or two) alone conflicts with is moved out of their disks and becomes a seed if
/// nothing conflicts with it there. Off gives the plain maximal independent set of the
/// candidates. bench/run's graded scene, seeds 1-7, OneBlocker -> TwoBlockers: 244.0k -> 254.7k
/// seeds, radius-edge p99 1.046 -> 1.034, max 1.28-1.38 -> 1.26-1.32, the gap filling's thread
/// seconds 0.063 -> 0.168 (the process 0.32 -> 0.38 s); with sizes halved, seeds 1-5: p99 1.058
/// -> 1.051, max 1.328-1.372 -> 1.295-1.340, the process 1.12 -> 1.32 s. TwoBlockers is the
/// default: with its candidates in a gap's seed's disk left unmoved (pushIntoGaps) it costs
/// 0.308 -> 0.356 s on the graded scene and 1.04 -> 1.24 s with sizes halved (1.06 million
/// seeds/s), for max <= 1.35 on seeds 1-12 of the graded scene (OneBlocker: 1.384, 1.380, 1.361
/// on seeds 4, 5, 12) and on 7 of seeds 1-8 with sizes halved (seed 6: 1.386, OneBlocker 1.323
/// there but 1.372 on seed 3).
enum class GapFilling {
  Off,
  OneBlocker,  ///< candidates with one blocker, pushed along blocker -> candidate
  TwoBlockers  ///< also those with two, projected out of both disks in turn
};

/// The modes with their names in scene files (generator.gap_filling) and on the command line.
constexpr std::array<std::pair<GapFilling, const char*>, 3> kGapFillingNames = {
    {{GapFilling::OneBlocker, "one_blocker"}, {GapFilling::TwoBlockers, "two_blockers"}, {GapFilling::Off, "off"}}};

/// The name of a mode (kGapFillingNames).
inline const char* gapFillingName(GapFilling mode) {
  for (const auto& [m, name] : kGapFillingNames)
    if (m == mode) return name;
  return "";
}

/// The mode of a name (kGapFillingNames), if it is one.
inline std::optional<GapFilling> gapFillingNamed(const std::string& name) {
  for (const auto& [mode, n] : kGapFillingNames)
    if (name == n) return mode;
  return std::nullopt;
}

struct PointGenerationOptions {
  std::uint64_t seed = 1;      ///< the same seed gives the same points for any thread count
  int oversampling = 2;        ///< L: L^D stratified candidates per octree leaf
  int threads = 0;             ///< worker threads; 0: all cores
  std::uint64_t maxPoints = 100'000'000;  ///< refuse (LimitError) before larger work
  /// Streamed generation only: the most leaves one block of the octree should hold (blocks are
  /// halved until they fit, down to the coarsest leaf level; a block holds whole tiles). It
  /// bounds the memory, never changes the points.
  std::uint64_t blockLeaves = std::uint64_t{1} << 22;
  /// Tiles select by strike-out, each seed striking out the candidates it conflicts with (tiles
  /// of one g whose leaves have one level through their lattice of cells, the others through
  /// buckets by class of g), instead of each candidate querying a seed grid: faster, the same
  /// points. Off only to compare the two.
  bool strikeSelection = true;
  /// How tiles where g varies fill the gaps their greedy selection leaves (GapFilling).
  GapFilling gapFilling = GapFilling::TwoBlockers;
  ProgressFn progress;         ///< optional progress callback (main thread only)
};

struct PointGenerationStats {
  std::uint64_t octreeLeaves = 0;        ///< kept leaves (inside or crossing the domain)
  std::uint64_t balanceSplits = 0;       ///< leaves added by the 2:1 balance
  std::uint64_t unresolvedLeaves = 0;    ///< leaves at the depth limit still too large (0: 1-sample holds)
  int octreeDepth = 0;
  std::uint64_t candidatesGenerated = 0; ///< stratified cells drawn (at most L^D per leaf)
  std::uint64_t candidates = 0;          ///< candidates inside the domain (the oversampling P)
  std::uint64_t points = 0;              ///< seeds (the maximal independent set S), fixed ones included
  std::uint64_t fixedPoints = 0;         ///< of which placed before the filter
  std::uint64_t tiles = 0;               ///< tiles of the parallel filter
  std::uint64_t latticeTiles = 0;        ///< of which selected through their lattice of cells
  std::uint64_t latticeCandidates = 0;   ///< the candidates of those tiles
  int tileLevel = 0;
  std::uint64_t blocks = 0;              ///< streamed only: octree blocks filtered one after the other
  std::uint64_t haloSeeds = 0;           ///< seeds loaded from neighbour tiles (and fixed ones), summed over tiles
  std::uint64_t gapSeeds = 0;            ///< seeds added by the gap filling (PointGenerationOptions::gapFilling)
  double maxSpacing = 0;                 ///< sound upper bound of g over the domain's box
  double secondsOctree = 0;
  double secondsFilter = 0;              ///< oversampling and filtering (wall clock)
  double secondsMerge = 0;               ///< handing the tiles' seeds to the receiver (the copy, or the rows written)
  double cpuSecondsCandidates = 0;       ///< of the filter, summed over workers: drawing and ordering candidates
  double cpuSecondsHalo = 0;             ///< ... loading the neighbours' seeds
  double cpuSecondsSelect = 0;           ///< ... the greedy independent set
  double cpuSecondsGaps = 0;             ///< ... the gap filling
};

/// Seeds placed before the filter (e.g. on the domain's boundary): candidates conflict with them
/// by the same rule ||p - q|| < min(g(p), g(q)), with g(q) given here; they lead the result.
template <int D>
struct FixedSeeds {
  std::vector<Vec<D>> points;
  std::vector<double> spacing;  ///< g at each point (length units), same size as points
};

/// A seed with its spacing g (length units).
template <int D>
struct SpacedPoint {
  Vec<D> x;
  double g;
};

/// @brief Where generateWellSpacedPointsInto puts the seeds, with no gathering copy of its own:
/// prepare(total) once, then write(first, seeds, n) for disjoint ranges [first, first + n) that
/// cover [0, total) (the fixed seeds, then each tile's), from several threads at once.
template <int D>
struct SeedReceiver {
  std::function<void(std::size_t total)> prepare;
  std::function<void(std::size_t first, const SpacedPoint<D>* seeds, std::size_t n)> write;
};

/// @brief A SeedReceiver that fills points and spacing, sized at prepare() on huge pages (a page
/// fault per 4 KiB page of fresh memory cost about 12 us on the benchmark machine) and written
/// by the workers in parallel. Point: anything with point[k] for k < D (Vec<D>, std::array).
template <int D, class Point>
SeedReceiver<D> seedVectorsReceiver(std::vector<Point>& points, std::vector<double>& spacing) {
  SeedReceiver<D> into;
  into.prepare = [&points, &spacing](std::size_t total) {
    reservePopulated(points, total);
    reservePopulated(spacing, total);
    points.resize(total);
    spacing.resize(total);
  };
  into.write = [&points, &spacing](std::size_t first, const SpacedPoint<D>* seeds, std::size_t n) {
    for (std::size_t i = 0; i < n; ++i) {
      for (int k = 0; k < D; ++k) points[first + i][k] = seeds[i].x[k];
      spacing[first + i] = seeds[i].g;
    }
  };
  return into;
}

template <int D>
struct PointGenerationResult {
  std::vector<Vec<D>> points;   ///< the fixed seeds, then each tile's in tile (Morton) order
  std::vector<double> spacing;  ///< g at each seed
  PointGenerationStats stats;
};

/// @brief Generate a g-spaced (2 + alpha_g)-sample of the domain, g = scale * field.
/// Candidates are grouped in tiles of side >= max g; tiles of the same parity class (2^D colours)
/// cannot conflict, so each colour is filtered in parallel, each tile greedily in the priority
/// order of its candidates (a hash of the seed and the candidate's cell). The result is the greedy
/// maximal independent set for the order (colour, tile, priority): the same for any thread count.
/// A tile's seeds depend only on its candidates, the fixed seeds and its neighbours of lower
/// colour, so any schedule respecting that (e.g. a wavefront over blocks) gives the same set.
/// @param domain the CSG domain (exact membership decides which candidates are kept)
/// @param field the spacing formula ls (bound to its distance grid if it has boundary terms)
/// @param scale the factor of the paper's Lemma 6 (beta / alpha, or 1)
/// @param fixed seeds that are part of the set from the start (none by default)
/// @throw LimitError if the octree or the point count would exceed options.maxPoints
/// @throw std::invalid_argument if fixed.points and fixed.spacing differ in size
template <int D>
PointGenerationResult<D> generateWellSpacedPoints(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                  double scale, const PointGenerationOptions& options,
                                                  const FixedSeeds<D>& fixed = FixedSeeds<D>{});

/// Receives seeds in order: n points with their g (valid during the call only).
/// @brief generateWellSpacedPoints, the seeds handed to out in the same order (see SeedReceiver):
/// the caller's storage is filled directly, in parallel. Same throws.
template <int D>
PointGenerationStats generateWellSpacedPointsInto(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                  double scale, const PointGenerationOptions& options,
                                                  const FixedSeeds<D>& fixed, const SeedReceiver<D>& out);

/// Receives the streamed seeds in their order, n at a time.
template <int D>
using SeedSink = std::function<void(const SpacedPoint<D>* seeds, std::size_t n)>;

/// @brief generateWellSpacedPoints with bounded memory: the same seeds, in the same order, handed
/// to sink (the fixed seeds first, then the tiles' in tile order) instead of gathered. The octree
/// is built in blocks (nodes of a tree level, see PointGenerationOptions::blockLeaves) twice: a
/// first pass counts the leaves (the tile level depends on the count, as in memory), the second
/// filters block after block in Morton order. A tile is filtered once its neighbours of lower
/// colour are (those in blocks ahead are filtered early, their blocks built on demand); its
/// seeds are emitted with its block and freed once its neighbours of higher colour are filtered;
/// a block's leaves are freed once all its tiles are filtered. Memory: a few blocks' leaves and
/// the seeds of the tiles along the front, not the whole set.
/// @return the statistics of generateWellSpacedPoints (the same counts; secondsMerge: in sink)
/// @throw LimitError, std::invalid_argument as generateWellSpacedPoints, or what sink throws
template <int D>
PointGenerationStats generateWellSpacedPointsStreamed(const CsgDomain<D>& domain, const SpacingField<D>& field,
                                                      double scale, const PointGenerationOptions& options,
                                                      const FixedSeeds<D>& fixed, const SeedSink<D>& sink);

}  // namespace wellspaced
