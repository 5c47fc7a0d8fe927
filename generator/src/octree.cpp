#include "wellspaced/generator/octree.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "flat_hash_map.h"
#include "wellspaced/generator/huge_pages.h"
#include "wellspaced/generator/random.h"
#include "format_count.h"
#include "stratified_cells.h"
#include "wellspaced/errors.h"

namespace wellspaced {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A split node of the tree under construction; the nodes of one level are kept sorted by code.
struct SplitNode {
  std::uint64_t code = 0;         ///< Morton code at its level
  std::uint16_t childClasses = 0; ///< BoxClass of child c in bits 2c, 2c + 1
  /// The evaluated node (this one or an ancestor) whose bounds decided this split: every node
  /// that is not Outside at the levels blockLevel + 1 ... forcedUntil - 1 below it is split.
  std::uint8_t blockLevel = 0;
  std::uint8_t forcedUntil = 0;
  bool leavesProven = false;      ///< and the nodes at forcedUntil below it are leaves
  bool inside = false;            ///< class Inside (its children inherit it)
  /// The parent's blockLevel: the nodes of the parent's level inside the ancestor at this level
  /// are all split (or Outside), so the balance need not look them up. Own level: none.
  std::uint8_t coverLevel = 0;
};

constexpr std::size_t kGrain = 1024;  ///< nodes per parallel chunk (fixed: results never depend on threads)

BoxClass childClass(const SplitNode& n, int child) { return BoxClass((n.childClasses >> (2 * child)) & 3u); }

template <int D>
int keptChildren(const SplitNode& n) {
  int count = 0;
  for (int c = 0; c < (1 << D); ++c) count += childClass(n, c) != BoxClass::Outside;
  return count;
}

/// Runs produce(begin, end, out) over fixed chunks of [0, n) in parallel and returns the chunks'
/// outputs concatenated in chunk order.
template <class T, class Produce>
std::vector<T> parallelConcat(tbb::task_arena& arena, std::size_t n, const Produce& produce) {
  const std::size_t chunks = (n + kGrain - 1) / kGrain;
  std::vector<std::vector<T>> parts(chunks);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      produce(c * kGrain, std::min(n, (c + 1) * kGrain), parts[c]);
    });
  });
  std::size_t total = 0;
  for (const auto& p : parts) total += p.size();
  std::vector<T> out;
  out.reserve(total);
  for (auto& p : parts) {
    out.insert(out.end(), p.begin(), p.end());
    std::vector<T>().swap(p);
  }
  return out;
}

/// Index of the first node of a sorted level with a code >= `code`.
std::size_t lowerBound(const std::vector<SplitNode>& level, std::uint64_t code) {
  return std::size_t(std::lower_bound(level.begin(), level.end(), code,
                                      [](const SplitNode& n, std::uint64_t c) { return n.code < c; }) -
                     level.begin());
}

/// Index of the node with `code` in a sorted level, or -1.
long findNode(const std::vector<SplitNode>& level, std::uint64_t code) {
  const std::size_t i = lowerBound(level, code);
  return i < level.size() && level[i].code == code ? long(i) : -1;
}

/// The nodes of each level that a build keeps: the whole tree, or for a block the nodes whose
/// cells at the halo level are within one cell of the block (and their ancestors).
template <int D>
struct NodeFilter {
  bool all = true;
  int haloLevel = 0;
  std::array<std::uint32_t, D> lo{}, hi{};  ///< cell range at haloLevel, inclusive

  bool keeps(int level, std::uint64_t code) const { return all || overlap(level, code, false); }
  /// Whether every child of a kept node is kept (then the children need no test).
  bool keepsChildren(int level, std::uint64_t code) const {
    return all || level >= haloLevel || overlap(level, code, true);
  }

 private:
  /// Whether the node's cells at haloLevel meet (or, with `within`, lie within) the range.
  bool overlap(int level, std::uint64_t code, bool within) const {
    const ICoord<D> c = mortonDecode<D>(code);
    for (int i = 0; i < D; ++i) {
      std::uint64_t first, last;
      if (level <= haloLevel) {
        first = std::uint64_t(c[i]) << (haloLevel - level);
        last = first + (std::uint64_t{1} << (haloLevel - level)) - 1;
      } else {
        first = last = c[i] >> (level - haloLevel);
      }
      if (within ? first < lo[i] || last > hi[i] : last < lo[i] || first > hi[i]) return false;
    }
    return true;
  }
};

/// The split rule's threshold of each level: a node of side s splits while min g < sqrt(D) s / L.
template <int D>
std::array<double, kMaxTreeLevel + 1> splitThresholds(double rootSide, int oversampling) {
  std::array<double, kMaxTreeLevel + 1> threshold;
  for (int l = 0; l <= kMaxTreeLevel; ++l)
    threshold[l] = std::sqrt(double(D)) / oversampling * (rootSide / double(std::uint64_t{1} << l));
  return threshold;
}

/// The first level below `level` whose threshold an upper bound hi of g does not exceed: every
/// descendant above it splits, whatever its own lower bound (which is <= g <= hi).
int firstUnforcedLevel(const std::array<double, kMaxTreeLevel + 1>& threshold, int level, double hi) {
  int m = level + 1;
  while (m < kMaxTreeLevel && threshold[m] > hi) ++m;
  return m;
}

/// The side kLeafFill * T(g) of the leaves where g is constant on the ladder of spacing g, with
/// T(g) = L g / sqrt(D) the largest side whose lower bound g keeps a leaf from splitting.
template <int D>
double leafSideOf(double g, int oversampling) {
  return BalancedOctree<D>::kLeafFill * oversampling * g / std::sqrt(double(D));
}

/// @brief The spacing on which to align the tree's leaves: the g* whose leaves fill kLeafFill of
/// their split threshold T(g) = L g / sqrt(D) (sides kLeafFill T(g*) 2^k). Leaves come in powers
/// of two: aligned on one spacing, the leaves where g is 5/4 of it fill 0.72 and take 2x the
/// candidates (a leaf where g is constant gets L^D cells; a graded one, as few as its bound of g
/// allows, see stratifiedCells). The candidates of each alignment are predicted from samples of
/// g, one in each cell of a regular grid over the domain's box at a random point of it (a fixed
/// hash; those inside the domain): at each, the leaf is the cube of the largest side s of the
/// ladder with s <= T(lo), lo the field's lower bound over the cube of side s around the sample
/// (as the tree splits), its cells per volume cells(s, lo) / s^D. Cell centres would alias with
/// axis-aligned zones of g (a boundary term's graded shell 0.017 thick at 1/32 from the faces
/// took a third of the samples and a tenth of the volume, and the prediction preferred gMin's
/// alignment, which drew 21.6 candidates per seed against 13.4). The alignments tried: gMin (g's
/// lower bound over the domain) and the least samples of the kTriedBins heaviest bins of the
/// samples' log2(g / gMin) modulo 1, weighted by their seeds per volume (1 / g^D); the one of
/// fewest predicted cells (ties: the first tried) is taken if it predicts a tenth fewer cells than
/// gMin (kLeastPredictedGain), else gMin; gMin also when fewer than kFewestSamples samples lie
/// inside the domain.
/// Deterministic: fixed points, evaluated in parallel (threads: 0 for all cores), each sum taken
/// in the points' order.
template <int D>
double alignedSpacing(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale, double gMin,
                      const AABB<D>& box, int oversampling, int threads) {
  constexpr int kSamplesPerAxis = D == 3 ? 16 : 64;
  constexpr int kOctaveBins = 64;
  constexpr int kTriedBins = 4;
  constexpr int kFewestSamples = 32;
  // The prediction ignores the leaves that cross the boundary and where the tree's cubes lie;
  // measured against it (fewer cells than gMin's alignment, predicted / candidates per seed):
  // graded-bracket 30% / 19%, block-with-hole 36% / 34%, two-galaxies 41% / 34%, bench/run's
  // graded scene 38% / 38%, the same with g halved 38% / 38%; thin-slab predicts no gain.
  constexpr double kLeastPredictedGain = 0.1;
  constexpr int kMostHalvings = 8;  // a sample's leaf below 2^-8 of its g's leaf: taken as that
  struct Sample {
    Vec<D> x;
    double g;
  };
  // Measured on bench/run's graded scene, 7 interleaved runs: the octree phase 16.8 -> 13.8 ms
  // against evaluating the points one after the other (7 ms of it: a scattered g costs 1.7 us, the
  // grid's caches cold).
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  const auto inParallel = [&](std::size_t n, const auto& body) {
    arena.execute([&] { tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) { body(i); }); });
  };
  std::array<int, D> grid;
  grid.fill(kSamplesPerAxis);
  std::vector<Sample> points;
  forEachCell<D>(grid, [&](int j, const std::array<int, D>& at) {
    Vec<D> x;
    for (int k = 0; k < D; ++k) {
      const double u = unitInterval(mix64(std::uint64_t(j) * D + std::uint64_t(k)));
      x[k] = box.lo[k] + (box.hi[k] - box.lo[k]) * ((at[k] + u) / kSamplesPerAxis);
    }
    points.push_back({x, 0});
  });
  // g at each point inside the domain (0 outside), then the samples in the points' order.
  inParallel(points.size(), [&](std::size_t i) {
    points[i].g = domain.contains(points[i].x) ? scale * field.value(points[i].x) : 0;
  });
  std::vector<Sample> samples;
  std::array<double, kOctaveBins> weight{}, least;
  least.fill(std::numeric_limits<double>::infinity());
  for (const Sample& point : points) {
    const double g = point.g;
    if (!(g >= gMin) || !std::isfinite(g)) continue;
    samples.push_back(point);
    const double octaves = std::log2(g / gMin);
    const int bin = std::min(kOctaveBins - 1, int((octaves - std::floor(octaves)) * kOctaveBins));
    weight[std::size_t(bin)] += std::pow(gMin / g, double(D));
    least[std::size_t(bin)] = std::min(least[std::size_t(bin)], g);
  }
  if (int(samples.size()) < kFewestSamples) return gMin;
  std::vector<double> tried{gMin};
  std::array<int, kOctaveBins> bins;
  for (int b = 0; b < kOctaveBins; ++b) bins[std::size_t(b)] = b;
  std::stable_sort(bins.begin(), bins.end(), [&](int a, int b) { return weight[std::size_t(a)] > weight[std::size_t(b)]; });
  for (int i = 0; i < kTriedBins && weight[std::size_t(bins[std::size_t(i)])] > 0; ++i)
    if (const double g = least[std::size_t(bins[std::size_t(i)])]; g != gMin) tried.push_back(g);

  const double threshold = oversampling / std::sqrt(double(D));  // T(g) = threshold * g
  // g's bounds over the cube of this side centred at x.
  const auto boundsAround = [&](const Vec<D>& x, double side) {
    AABB<D> cube;
    for (int k = 0; k < D; ++k) {
      cube.lo[k] = x[k] - side / 2;
      cube.hi[k] = x[k] + side / 2;
    }
    const Interval b = field.bounds(cube);
    return Interval{scale * b.lo, scale * b.hi};
  };
  double best = gMin, fewest = std::numeric_limits<double>::infinity(), cellsAtGMin = 0;
  std::vector<double> cellsAt(samples.size());
  for (const double anchor : tried) {
    const double ladder = leafSideOf<D>(anchor, oversampling);
    inParallel(samples.size(), [&](std::size_t i) {
      const Sample& p = samples[i];
      // The largest side of the ladder within T(g(x)), halved while its cube's bound needs it.
      double side = std::ldexp(ladder, int(std::floor(std::log2(threshold * p.g / ladder))));
      Interval b = boundsAround(p.x, side);
      for (int halvings = 1; halvings < kMostHalvings && side > threshold * b.lo; ++halvings) {
        side /= 2;
        b = boundsAround(p.x, side);
      }
      int count = cellsPerLeaf<D>(oversampling);
      // Where g is constant the leaves fill kLeafFill of T(g) by design (leafSideOf), and more
      // fill means fewer candidates and a worse set (radius-edge p99/max at constant spacing:
      // 1.086/1.322 at 0.9, 1.103/1.388 at 1): a constant leaf larger than that side (a hair
      // over, for rounding) is counted as its half, so that an alignment gains only by filling
      // the constant zones less. (examples/block-with-hole aligned on 0.00443 filled its boundary
      // zone of g = 0.004 to 0.997: 11.5 candidates per seed, radius-edge p99/max 1.094/1.480;
      // on 0.004, 14.0 and 1.081/1.393.)
      if (b.lo < b.hi)
        count = cellCount<D>(stratifiedCells<D>(side, b.lo, oversampling, 0));
      else if (side > leafSideOf<D>(b.lo, oversampling) * (1 + 1e-9))
        side /= 2;
      cellsAt[i] = count / std::pow(side, double(D));
    });
    double cells = 0;
    for (const double c : cellsAt) cells += c;
    if (anchor == tried.front()) cellsAtGMin = cells;
    if (cells < fewest) {
      fewest = cells;
      best = anchor;
    }
  }
  return fewest < (1 - kLeastPredictedGain) * cellsAtGMin ? best : gMin;
}

}  // namespace

template <int D>
double octreeRootSide(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale, int oversampling,
                      int threads) {
  const AABB<D> domainBox = domain.bounds();
  const double extent = domainBox.maxExtent();
  if (domainBox.empty() || !(extent > 0)) return extent;
  const Interval g = field.bounds(domainBox);
  const double gMin = scale * g.lo;
  if (!(gMin > 0) || !std::isfinite(gMin)) return extent;
  const double gFill = g.lo == g.hi ? gMin : alignedSpacing(domain, field, scale, gMin, domainBox, oversampling, threads);
  const double leaf = leafSideOf<D>(gFill, oversampling);
  if (!(leaf > 0) || !std::isfinite(leaf) || leaf >= extent) return extent;
  // leaf * 2^k for the least k that reaches the extent (exact: a power of two times leaf).
  int k = int(std::ceil(std::log2(extent / leaf)));
  while (std::ldexp(leaf, k) < extent) ++k;
  while (k > 0 && std::ldexp(leaf, k - 1) >= extent) --k;
  return std::ldexp(leaf, k);
}

template <int D>
int BalancedOctree<D>::coarsestLeafLevel(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                                         int oversampling, double rootSide) {
  const AABB<D> domainBox = domain.bounds();
  if (domainBox.empty()) return 0;
  AABB<D> rootBox;
  for (int i = 0; i < D; ++i) {
    rootBox.lo[i] = domainBox.lo[i];
    rootBox.hi[i] = domainBox.lo[i] + rootSide;
  }
  if (domain.classify(rootBox) == BoxClass::Outside) return 0;
  const Interval b = field.bounds(rootBox);
  const auto threshold = splitThresholds<D>(rootSide, oversampling);
  if (!(scale * b.lo < threshold[0])) return 0;  // the root is the only leaf
  return firstUnforcedLevel(threshold, 0, scale * b.hi);
}

template <int D>
AABB<D> BalancedOctree<D>::nodeBox(int level, const ICoord<D>& c) const {
  const double s = side(level);
  AABB<D> b;
  for (int i = 0; i < D; ++i) {
    b.lo[i] = rootLo_[i] + s * c[i];
    b.hi[i] = b.lo[i] + s;
  }
  return b;
}

template <int D>
AABB<D> BalancedOctree<D>::leafBox(const OctreeLeaf& leaf) const {
  return nodeBox(leaf.level, mortonDecode<D>(leaf.code >> (D * (kMaxTreeLevel - leaf.level))));
}

template <int D>
long BalancedOctree<D>::findLeaf(const Vec<D>& x) const {
  const double cells = double(std::uint64_t{1} << kMaxTreeLevel);
  ICoord<D> c;
  for (int i = 0; i < D; ++i) {
    const double t = (x[i] - rootLo_[i]) / rootSide_;
    if (!(t >= 0 && t <= 1)) return -1;
    c[i] = static_cast<std::uint32_t>(std::min(cells - 1, std::floor(t * cells)));
  }
  const std::uint64_t code = mortonEncode<D>(c);
  auto it = std::upper_bound(leaves_.begin(), leaves_.end(), code,
                             [](std::uint64_t v, const OctreeLeaf& l) { return v < l.code; });
  if (it == leaves_.begin()) return -1;
  --it;
  const int shift = D * (kMaxTreeLevel - it->level);
  return (it->code >> shift) == (code >> shift) ? long(it - leaves_.begin()) : -1;
}

template <int D>
BalancedOctree<D>::BalancedOctree(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                                  const OctreeOptions& options) {
  build(domain,
        options.rootSide > 0 ? options.rootSide
                             : octreeRootSide(domain, field, scale, options.oversampling, options.threads),
        [&](const AABB<D>& box) {
          const Interval b = field.bounds(box);
          return Interval{scale * b.lo, scale * b.hi};
        },
        true, options);
}

template <int D>
BalancedOctree<D>::BalancedOctree(const CsgDomain<D>& domain, const LowerBound& gLowerBound,
                                  const OctreeOptions& options) {
  build(domain, options.rootSide > 0 ? options.rootSide : domain.bounds().maxExtent(),
        [&](const AABB<D>& box) { return Interval{gLowerBound(box), std::numeric_limits<double>::infinity()}; },
        false, options);
}

template <int D>
template <class Bounds>
void BalancedOctree<D>::build(const CsgDomain<D>& domain, double rootSide, const Bounds& bounds,
                              bool monotoneBounds, const OctreeOptions& options) {
  constexpr int kChildren = 1 << D;
  const AABB<D> domainBox = domain.bounds();
  rootLo_ = domainBox.lo;
  rootSide_ = rootSide;
  if (!(rootSide >= domainBox.maxExtent()))
    throw std::invalid_argument("octree: the root cube's side must reach the domain's largest extent " +
                                std::to_string(domainBox.maxExtent()) + ", got " + std::to_string(rootSide));
  if (domainBox.empty()) return;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  auto t0 = std::chrono::steady_clock::now();

  const auto threshold = splitThresholds<D>(rootSide_, options.oversampling);

  // Splits of each level, sorted by code.
  std::vector<std::vector<SplitNode>> levels(kMaxTreeLevel + 1);
  const AABB<D> rootBox = nodeBox(0, ICoord<D>{});
  const BoxClass rootClass = domain.classify(rootBox);
  ++stats_.classifications;
  if (rootClass == BoxClass::Outside) return;
  const Interval rootBounds = bounds(rootBox);
  ++stats_.boundEvaluations;
  if (!(rootBounds.lo < threshold[0])) {
    if (options.blockLevel != 0)
      throw std::invalid_argument("octree block: expected level 0 (the root is the only leaf), got level " +
                                  std::to_string(options.blockLevel));
    leaves_.push_back({0, 0, rootClass == BoxClass::Inside});
    stats_.leaves = 1;
    return;
  }
  SplitNode root;
  root.forcedUntil = std::uint8_t(firstUnforcedLevel(threshold, 0, rootBounds.hi));
  root.leavesProven = monotoneBounds && rootBounds.lo >= threshold[root.forcedUntil];
  root.inside = rootClass == BoxClass::Inside;
  levels[0].push_back(root);
  // Every node above this level that is not Outside splits: the balance has nothing to do there.
  const int coarsestLeafLevel = levels[0][0].forcedUntil;
  stats_.coarsestLeafLevel = coarsestLeafLevel;

  const int blockLevel = options.blockLevel;
  if (blockLevel < 0 || blockLevel > coarsestLeafLevel ||
      options.blockCode >> (D * blockLevel) != 0)
    throw std::invalid_argument("octree block: expected a level in [0, " + std::to_string(coarsestLeafLevel) +
                                "] and a code below 2^(" + std::to_string(D) + " * level), got level " +
                                std::to_string(blockLevel) + ", code " + std::to_string(options.blockCode));
  // A block's leaves follow from the split nodes whose cells at the coarsest leaf level are within
  // one cell of the block (see the proof at the leaves below).
  NodeFilter<D> filter;
  if (blockLevel > 0) {
    filter.all = false;
    filter.haloLevel = coarsestLeafLevel;
    const ICoord<D> b = mortonDecode<D>(options.blockCode);
    const int shift = coarsestLeafLevel - blockLevel;
    const std::int64_t lastCell = (std::int64_t{1} << coarsestLeafLevel) - 1;
    for (int i = 0; i < D; ++i) {
      filter.lo[i] = std::uint32_t(std::max<std::int64_t>(0, (std::int64_t(b[i]) << shift) - 1));
      filter.hi[i] = std::uint32_t(std::min<std::int64_t>(lastCell, (std::int64_t(b[i] + 1) << shift)));
    }
  }

  // 1. The split rule, level by level: the children of each level's splits are classified, and
  // evaluated unless an ancestor's bounds decided them. Two passes over fixed chunks of the
  // parents: decide (one byte per child), then write the splits at their final places.
  constexpr std::uint8_t kSplit = 0x80, kEvaluated = 0x40, kProven = 0x20, kUntil = 0x1f;
  std::atomic<std::uint64_t> keptLeaves{0}, unresolved{0}, unresolvedInBlock{0}, evaluations{0}, forced{0},
      classifications{0};
  // Whether the node (level >= blockLevel, code) lies in the block.
  auto inBlock = [&](int level, std::uint64_t code) {
    return (code >> (D * (level - blockLevel))) == options.blockCode;
  };
  int deepest = 0;
  for (int level = 0; level < kMaxTreeLevel && !levels[level].empty(); ++level) {
    deepest = level;
    const int child = level + 1;
    auto& parents = levels[level];
    const std::size_t chunks = (parents.size() + kGrain - 1) / kGrain;
    std::vector<std::uint8_t> decisions;
    reservePopulated(decisions, parents.size() * kChildren);
    decisions.resize(parents.size() * kChildren);
    std::vector<std::size_t> chunkStart(chunks + 1, 0);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t chunk) {
        std::uint64_t leavesHere = 0, unresolvedHere = 0, evaluationsHere = 0, forcedHere = 0, classifiedHere = 0;
        std::size_t splitsHere = 0;
        for (std::size_t i = chunk * kGrain, end = std::min(parents.size(), i + kGrain); i < end; ++i) {
          SplitNode& n = parents[i];
          std::uint8_t* decision = &decisions[i * kChildren];
          const bool filterChildren = !filter.keepsChildren(level, n.code);
          std::uint16_t classes = 0;
          for (int c = 0; c < kChildren; ++c) {
            const std::uint64_t code = n.code << D | std::uint64_t(c);
            BoxClass cls = BoxClass::Inside;
            AABB<D> box;
            if (!n.inside) {
              box = nodeBox(child, mortonDecode<D>(code));
              cls = domain.classify(box);
              ++classifiedHere;
            }
            classes |= std::uint16_t(unsigned(cls) << (2 * c));
            if (cls == BoxClass::Outside || (filterChildren && !filter.keeps(child, code))) continue;
            if (n.forcedUntil > child) {
              decision[c] = kSplit | (n.leavesProven ? kProven : 0) | n.forcedUntil;
              ++forcedHere;
              continue;
            }
            if (n.forcedUntil == child && n.leavesProven) {
              ++leavesHere;
              continue;
            }
            if (n.inside) box = nodeBox(child, mortonDecode<D>(code));
            const Interval b = bounds(box);
            ++evaluationsHere;
            if (!(b.lo < threshold[child])) {
              ++leavesHere;
            } else if (child == kMaxTreeLevel) {
              ++leavesHere;
              ++unresolvedHere;
              if (inBlock(child, code)) ++unresolvedInBlock;
            } else {
              const int until = firstUnforcedLevel(threshold, child, b.hi);
              const bool proven = monotoneBounds && b.lo >= threshold[until];
              decision[c] = kSplit | kEvaluated | (proven ? kProven : 0) | std::uint8_t(until);
            }
          }
          n.childClasses = classes;
          for (int c = 0; c < kChildren; ++c) splitsHere += decision[c] >> 7;
        }
        chunkStart[chunk + 1] = splitsHere;
        keptLeaves += leavesHere;
        unresolved += unresolvedHere;
        evaluations += evaluationsHere;
        forced += forcedHere;
        classifications += classifiedHere;
      });
    });
    for (std::size_t c = 0; c < chunks; ++c) chunkStart[c + 1] += chunkStart[c];
    // Refuse before the next level is allocated.
    const std::uint64_t atLeast = keptLeaves + std::uint64_t(chunkStart[chunks]) * kChildren;
    if (atLeast > options.maxLeaves)
      throw LimitError("the spacing needs more than " + formatCount(double(atLeast)) +
                       " octree leaves, more than the limit " + formatCount(double(options.maxLeaves)) +
                       "; coarsen the spacing or raise the point limit");
    auto& next = levels[child];
    reservePopulated(next, chunkStart[chunks]);
    next.resize(chunkStart[chunks]);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t chunk) {
        SplitNode* out = next.data() + chunkStart[chunk];
        for (std::size_t i = chunk * kGrain, end = std::min(parents.size(), i + kGrain); i < end; ++i) {
          const SplitNode& n = parents[i];
          for (int c = 0; c < kChildren; ++c) {
            const std::uint8_t d = decisions[i * kChildren + c];
            if (!(d & kSplit)) continue;
            out->code = n.code << D | std::uint64_t(c);
            out->blockLevel = d & kEvaluated ? std::uint8_t(child) : n.blockLevel;
            out->forcedUntil = d & kUntil;
            out->leavesProven = d & kProven;
            out->inside = childClass(n, c) == BoxClass::Inside;
            out->coverLevel = n.blockLevel;
            ++out;
          }
        }
      });
    });
  }
  stats_.unresolvedLeaves = unresolved;
  stats_.blockUnresolvedLeaves = unresolvedInBlock;
  stats_.boundEvaluations += evaluations;
  stats_.forcedSplits = forced;
  stats_.secondsSplit = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();

  // 2. The 2:1 balance, from the deepest splits up: the splits of a level are final once the
  // level below has been processed (only it adds to them). Requirements at levels above the
  // coarsest leaf level hold already, and so do those inside the forced block of the parent.
  // The table: children on the sides of the parent given by the axes in `axes`, toward which a
  // child with index b steps out of its own parent.
  std::array<std::array<std::uint16_t, kChildren>, kChildren> sameSide{};
  for (int b = 0; b < kChildren; ++b)
    for (int axes = 0; axes < kChildren; ++axes)
      for (int a = 0; a < kChildren; ++a)
        if (((a ^ b) & axes) == 0) sameSide[b][axes] |= std::uint16_t(1u << a);
  // Class of the node (level, code) from the deepest existing ancestor down (that ancestor's
  // children's classes are known; below it, classification as the split rule would have done).
  auto hierarchicalClass = [&](int level, std::uint64_t code) {
    int a = level - 1;
    long index = -1;
    for (; a >= 0 && (index = findNode(levels[a], code >> (D * (level - a)))) < 0; --a) {
    }
    BoxClass cls = childClass(levels[a][index], int((code >> (D * (level - a - 1))) & (kChildren - 1)));
    for (int l = a + 2; l <= level && cls == BoxClass::Boundary; ++l) {
      cls = domain.classify(nodeBox(l, mortonDecode<D>(code >> (D * (level - l)))));
      ++classifications;
    }
    return cls;
  };
  for (int level = deepest; level > coarsestLeafLevel && level >= 1; --level) {
    const int up = level - 1;
    auto& upper = levels[up];
    const auto& lower = levels[level];
    FlatHashMap present(upper.size());
    for (const SplitNode& n : upper) present.put(nodeKey<D>(up, n.code), 0);
    const std::uint32_t cellsUp = std::uint32_t{1} << up;
    std::vector<std::uint64_t> missing = parallelConcat<std::uint64_t>(
        arena, lower.size(), [&](std::size_t begin, std::size_t end, std::vector<std::uint64_t>& out) {
          for (std::size_t i = begin; i < end; ++i) {
            const SplitNode& n = lower[i];
            const std::uint64_t parent = n.code >> D;
            unsigned kept = 0;
            for (int c = 0; c < kChildren; ++c) kept |= unsigned(childClass(n, c) != BoxClass::Outside) << c;
            if (kept == 0) continue;
            const int b = int(n.code & (kChildren - 1));
            const ICoord<D> pc = mortonDecode<D>(parent);
            for (int axes = 1; axes < kChildren; ++axes) {
              if ((kept & sameSide[b][axes]) == 0) continue;
              ICoord<D> p = pc;
              bool valid = true;
              for (int k = 0; k < D; ++k) {
                if (!(axes >> k & 1)) continue;
                if (b >> k & 1) {
                  valid = valid && pc[k] + 1 < cellsUp;
                  p[k] = pc[k] + 1;
                } else {
                  valid = valid && pc[k] > 0;
                  p[k] = pc[k] - 1;
                }
              }
              if (!valid) continue;
              const std::uint64_t code = mortonEncode<D>(p);
              const int cover = n.coverLevel;
              if (cover <= up && (code >> (D * (up - cover))) == (n.code >> (D * (level - cover)))) continue;
              if (!present.contains(nodeKey<D>(up, code))) out.push_back(code);
            }
          }
        });
    if (missing.empty()) continue;
    std::sort(missing.begin(), missing.end());
    missing.erase(std::unique(missing.begin(), missing.end()), missing.end());
    std::vector<SplitNode> added;
    for (std::uint64_t code : missing) {
      const BoxClass cls = hierarchicalClass(up, code);
      if (cls == BoxClass::Outside) continue;
      SplitNode n;
      n.code = code;
      n.inside = cls == BoxClass::Inside;
      n.blockLevel = n.forcedUntil = n.coverLevel = std::uint8_t(up);
      for (int c = 0; c < kChildren; ++c) {
        BoxClass childCls = BoxClass::Inside;
        if (!n.inside) {
          childCls = domain.classify(nodeBox(level, mortonDecode<D>(code << D | std::uint64_t(c))));
          ++classifications;
        }
        n.childClasses |= std::uint16_t(unsigned(childCls) << (2 * c));
      }
      added.push_back(n);
    }
    stats_.balanceNodes += added.size();
    stats_.blockBalanceSplits +=
        std::uint64_t(std::count_if(added.begin(), added.end(), [&](const SplitNode& n) { return inBlock(up, n.code); })) *
        (kChildren - 1);
    const std::size_t before = upper.size();
    upper.insert(upper.end(), added.begin(), added.end());
    std::inplace_merge(upper.begin(), upper.begin() + long(before), upper.end(),
                       [](const SplitNode& a, const SplitNode& b) { return a.code < b.code; });
  }
  stats_.balanceSplits = stats_.balanceNodes * (kChildren - 1);
  stats_.classifications += classifications;
  stats_.secondsBalance = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();

  // 3. The leaves in Morton order: a depth-first walk over the sorted levels, whose cursors
  // advance in step (a level's splits are met in code order). The walk is cut at a level with
  // enough splits into subtrees that are counted, then written, in parallel.
  //
  // Why a block's leaves are the global tree's leaves inside it. Let h = coarsestLeafLevel >= the
  // block's level t. (i) Split-rule nodes are decided from their own ancestors only, so the
  // filtered split nodes are exactly the global ones that pass the filter (it keeps ancestors).
  // (ii) Each balance rule steps from a split node n at level k to a node adjacent to or equal to
  // parent(n); by induction a node derived from a split-rule node n0 is, at every level j, within
  // one cell (face, edge or corner neighbour, or equal) of anc_j(n0): the parent of a cell within
  // two cells of c is within one cell of parent(c). (iii) So a split node Y inside the block at a
  // level j >= h follows from an n0 whose level-h ancestor is within one cell of anc_h(Y), i.e.
  // of the block: n0 passed the filter, and the block build derives Y too (it skips only
  // requirements that are split-rule nodes, whose consequences follow from them as origins);
  // it derives nothing the global build does not (the rules are monotone). (iv) Above h every
  // node that is not Outside splits in both builds, so with t <= h the block and its parent are
  // split or Outside alike, and the children of the splits inside the block are the same leaves.
  struct Item {
    int level;            ///< a leaf at this level, or the root of a subtree at the cut
    std::uint64_t code;
    long subtree = -1;    ///< index in levels[cut]
    bool inside = false;
  };
  // Walk over the split nodes from (level, index) down, calling leaf(level, code, inside) for each
  // leaf and, at cut, subtree(index) instead of descending.
  std::array<std::size_t, kMaxTreeLevel + 2> cursor{};
  auto walk = [&](auto&& self, int level, std::size_t index, int cut, auto& leaf, auto& subtree,
                  std::array<std::size_t, kMaxTreeLevel + 2>& at) -> void {
    const SplitNode& n = levels[level][index];
    const auto& next = levels[level + 1];
    for (int c = 0; c < kChildren; ++c) {
      const std::uint64_t code = n.code << D | std::uint64_t(c);
      if (at[level + 1] < next.size() && next[at[level + 1]].code == code) {
        const std::size_t i = at[level + 1]++;
        if (level + 1 == cut)
          subtree(i);
        else
          self(self, level + 1, i, cut, leaf, subtree, at);
        continue;
      }
      const BoxClass cls = childClass(n, c);
      if (cls != BoxClass::Outside) leaf(level + 1, code, cls == BoxClass::Inside);
    }
  };

  // The block (the root for a whole tree): a split node, a leaf, or nothing.
  std::vector<Item> items;
  const std::uint64_t blockCode = options.blockCode;
  const long blockIndex = findNode(levels[blockLevel], blockCode);
  if (blockIndex < 0) {
    const long parent = blockLevel > 0 ? findNode(levels[blockLevel - 1], blockCode >> D) : -1;
    if (parent >= 0) {
      const BoxClass cls = childClass(levels[blockLevel - 1][parent], int(blockCode & (kChildren - 1)));
      if (cls != BoxClass::Outside) items.push_back({blockLevel, blockCode, -1, cls == BoxClass::Inside});
    }
  } else {
    // Cut where the subtrees are many enough to share out (the tree alone decides where).
    int cut = blockLevel;
    while (cut < deepest && levels[cut].size() < 4 * kGrain) ++cut;
    for (int l = blockLevel + 1; l <= deepest; ++l)
      cursor[l] = lowerBound(levels[l], blockCode << (D * (l - blockLevel)));
    if (cut == blockLevel) {
      items.push_back({blockLevel, blockCode, blockIndex, false});
    } else {
      auto leaf = [&](int level, std::uint64_t code, bool inside) { items.push_back({level, code, -1, inside}); };
      auto subtree = [&](std::size_t i) { items.push_back({cut, levels[cut][i].code, long(i), false}); };
      walk(walk, blockLevel, std::size_t(blockIndex), cut, leaf, subtree, cursor);
    }
  }

  // Count each item's leaves: in a subtree, every split node has its kept children as leaves
  // except those that are split themselves (all but the subtree's root).
  std::vector<std::uint64_t> offset(items.size() + 1, 0);
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, items.size(), [&](std::size_t k) {
      const Item& item = items[k];
      if (item.subtree < 0) {
        offset[k + 1] = 1;
        return;
      }
      std::uint64_t count = 1;
      for (int l = item.level; l <= deepest; ++l) {
        const int shift = D * (l - item.level);
        const std::size_t first = lowerBound(levels[l], item.code << shift);
        const std::size_t last = lowerBound(levels[l], (item.code + 1) << shift);
        for (std::size_t i = first; i < last; ++i) count += std::uint64_t(keptChildren<D>(levels[l][i])) - 1;
      }
      offset[k + 1] = count;
    });
  });
  for (std::size_t k = 0; k < items.size(); ++k) offset[k + 1] += offset[k];
  const std::uint64_t total = offset.back();
  if (total > options.maxLeaves)
    throw LimitError("the spacing needs " + formatCount(double(total)) + " octree leaves, more than the limit " +
                     formatCount(double(options.maxLeaves)) + "; coarsen the spacing or raise the point limit");
  reservePopulated(leaves_, total);
  leaves_.resize(total);
  // The shallowest leaf level on the way (the tile plan needs it: a pass over the leaves took 14
  // ms of the 10^7 cube's filter, on one thread).
  std::atomic<int> shallowest{kMaxTreeLevel};
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, items.size(), [&](std::size_t k) {
      const Item& item = items[k];
      OctreeLeaf* out = leaves_.data() + offset[k];
      int itemShallowest = kMaxTreeLevel;
      auto leaf = [&](int level, std::uint64_t code, bool inside) {
        *out++ = {code << (D * (kMaxTreeLevel - level)), std::uint64_t(level), inside};
        itemShallowest = std::min(itemShallowest, level);
      };
      if (item.subtree < 0) {
        leaf(item.level, item.code, item.inside);
      } else {
        std::array<std::size_t, kMaxTreeLevel + 2> at{};
        for (int l = item.level + 1; l <= deepest; ++l)
          at[l] = lowerBound(levels[l], item.code << (D * (l - item.level)));
        auto none = [](std::size_t) {};
        walk(walk, item.level, std::size_t(item.subtree), kMaxTreeLevel + 1, leaf, none, at);
      }
      for (int seen = shallowest.load(std::memory_order_relaxed);
           itemShallowest < seen && !shallowest.compare_exchange_weak(seen, itemShallowest, std::memory_order_relaxed);) {
      }
    });
  });
  stats_.shallowestLeafLevel = leaves_.empty() ? 0 : shallowest.load();
  std::uint64_t splits = 0;
  for (const auto& l : levels) splits += l.size();
  stats_.internalNodes = splits;
  stats_.leaves = leaves_.size();
  // The deepest level with a leaf: where the kept children outnumber the splits below.
  for (int l = deepest; l >= 0 && stats_.depth == 0; --l) {
    std::uint64_t kept = 0;
    for (std::size_t i = 0; i < levels[l].size() && kept <= levels[l + 1].size(); ++i)
      kept += std::uint64_t(keptChildren<D>(levels[l][i]));
    if (kept > levels[l + 1].size()) stats_.depth = l + 1;
  }
  stats_.secondsLeaves = secondsSince(t0);
}

template class BalancedOctree<2>;
template class BalancedOctree<3>;
template double octreeRootSide<2>(const CsgDomain<2>&, const SpacingField<2>&, double, int, int);
template double octreeRootSide<3>(const CsgDomain<3>&, const SpacingField<3>&, double, int, int);

}  // namespace wellspaced
