/// @file voxelize_openvdb.cpp
/// @brief CSG domain -> OpenVDB narrow-band signed-distance grid, and the domain's local feature
///        size estimate on the same lattice (see voxelize.h): the module libwellspaced_csg_openvdb,
///        loaded by voxelize.cpp on first use. With fields' vdb_grid_openvdb.cpp the only
///        translation unit of the project that includes OpenVDB headers.
///
/// When signedBound is exact inside (CsgDomain::exactInside) and the exterior band is thin, the
/// band is signedBound at its voxels (voxelize.cpp's analyticBandBlocks, computed while this module
/// loads; gridOfBlocks here). Otherwise:
///  1. Each primitive is rasterized as a level set with the requested band (spheres with
///     tools::createLevelSetSphere; boxes with exact distances at the band's voxels, which is what
///     tools::createLevelSetBox computes, several times faster).
///  2. The level sets are combined following the CSG tree with tools::csgUnion /
///     csgIntersection / csgDifference (in place). The result has the right sign everywhere but
///     not distances near creases (min/max of distances is not a distance).
///  3. Rebuild, the equivalent of tools::levelSetRebuild (mesh the zero crossing, then exact
///     distances to that mesh with tools::meshToVolume), with two changes:
///     - The mesh is made by dual contouring with the exact crossings and normals of the analytic
///       CSG (a QEF per cell), which keeps sharp edges and corners. VolumeToMesh places each
///       vertex at the average of its cell's crossings and cuts box corners by up to 2/sqrt(3)
///       voxel (1.15), more than the one-voxel accuracy the band promises.
///     - Distances are computed unsigned and the sign is taken from the CSG grid. The signed
///       meshToVolume decides inside/outside by flooding from the outside and fills enclosed
///       cavities in (a box minus a sphere inside it comes back as a solid box).
///  The band then holds, on both sides, Euclidean distances to a surface within a small fraction
///  of a voxel of the true boundary (planes and sharp features exact, curved parts O(h^2/R)).
#include "voxelize_module.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/Interpolation.h>
#include <openvdb/math/Proximity.h>
#include <openvdb/tools/LevelSetSphere.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "wellspaced/errors.h"

namespace wellspaced {

namespace {

using openvdb::FloatGrid;
using openvdb::FloatTree;

void initializeOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

/// What an analytic grid's index offset is a multiple of (indexOffset).
constexpr int kIndexOffsetStep = 16;

/// The distance grid: a narrow-band level set (world = (index - offset) * voxel size) whose every
/// value beyond the active band is -reach() inside and the exterior band's width outside (at
/// most reach()). Read-only after construction.
class VdbBoundaryDistance final : public BoundaryDistance<3> {
 public:
  /// @param reach the interior band's width (length units)
  /// @param offset the index of world point (0,0,0), a multiple of kWindow on each axis
  VdbBoundaryDistance(FloatGrid::ConstPtr grid, double voxelSize, double reach, const openvdb::Coord& offset)
      : grid_(std::move(grid)),
        tree_(&grid_->constTree()),
        invVoxel_(1.0 / voxelSize),
        offset_(offset),
        reach_(reach),
        id_(nextId()) {
    std::vector<const LeafNode*> leaves;
    leaves.reserve(tree_->leafCount());
    for (auto it = tree_->cbeginLeaf(); it; ++it) leaves.push_back(&*it);
    leafRanges_.resize(leaves.size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves.size(), 64), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const float* values = leaves[i]->buffer().data();
        LeafRanges& ranges = leafRanges_[i];
        for (int row = 0; row < kRows; ++row) {
          ranges.row[row] = rangeOf(values + row * kDim, 0, kDim - 1);
          ranges.whole.take(ranges.row[row]);
        }
      }
    });
    leafIndex_.reserve(leaves.size());
    for (std::size_t i = 0; i < leaves.size(); ++i) leafIndex_.emplace(leaves[i], std::uint32_t(i));
  }

  double distance(const Vec<3>& x) const override { return clamped(signedDistance(x, threadCache())); }

  /// distance() at n points, the thread's cache found once (a call of __tls_get_addr in a
  /// loaded module), 8 at a time in vector lanes where the processor has them (AVX-512F and
  /// VL) and all 8 stencils lie in the cache's windows (a filter leaf's candidates mostly do):
  /// the same values to the bit; the other groups one point at a time.
  void distances(const Vec<3>* x, std::size_t n, double* out) const override {
    ThreadCache& cache = threadCache();
#if defined(__x86_64__) && defined(__GNUC__)
    static const bool lanes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
#endif
    for (std::size_t first = 0; first < n; first += kLanes) {
      const int group = int(std::min(kLanes, n - first));
#if defined(__x86_64__) && defined(__GNUC__)
      if (lanes && windowedDistancesAvx512(x + first, group, cache, out + first)) continue;
#endif
      for (int i = 0; i < group; ++i) out[first + i] = clamped(signedDistance(x[first + i], cache));
    }
  }

  double reach() const override { return reach_; }

  /// The grid's memory and its leaf nodes' ranges' (bytes).
  std::uint64_t memoryBytes() const {
    return grid_->memUsage() + leafRanges_.size() * sizeof(LeafRanges) +
           leafIndex_.size() * (sizeof(std::pair<const LeafNode*, std::uint32_t>) + 2 * sizeof(void*));
  }

  /// @brief The bounds of distance() over the box from the grid's samples: x's trilinear value
  /// is a convex combination of the 8 samples around it, all within the box's stencil (the
  /// samples from floor(box.lo / h) to floor(box.hi / h) + 1), so |value| lies between the
  /// least and the largest |sample| there, and reaches 0 only if their signs differ. Exact for
  /// the interpolant over the stencil, which a box much larger than a voxel nearly fills; the
  /// default's gap of 2 sqrt(3) times the half-diagonal leaves a box of the band's size without
  /// a lower bound at all, however far from the boundary. A box within a voxel or two is bounded
  /// better by the default (its stencil reaches a voxel beyond it): both are sound, so the
  /// tighter of each is taken, for boxes of kLeastStencilVoxels and more. Samples are read a
  /// leaf node at a time, through its ranges (leafRanges_) where the stencil covers the whole
  /// node or whole rows of it: the same samples, the same bounds. A box over more than
  /// kMostLeafNodes leaf nodes (the octree's top levels) takes the default alone.
  void bounds(const AABB<3>& box, double& lo, double& hi) const override {
    BoundaryDistance<3>::bounds(box, lo, hi);
    if (box.maxExtent() * invVoxel_ < kLeastStencilVoxels) return;
    openvdb::Coord first, last;
    double leafNodes = 1;
    constexpr int kLog2Dim = int(LeafNode::LOG2DIM);
    for (int k = 0; k < 3; ++k) {
      const double a = box.lo[k] * invVoxel_, b = box.hi[k] * invVoxel_;
      if (!(a > -kFar && b < kFar && a <= b)) return;
      first[k] = int(std::floor(a)) + offset_[k];
      last[k] = int(std::floor(b)) + 1 + offset_[k];
      leafNodes *= double((last[k] >> kLog2Dim) - (first[k] >> kLog2Dim) + 1);
    }
    if (leafNodes > kMostLeafNodes) return;
    const Accessor& acc = accessor();
    SampleRange range;
    openvdb::Coord node;
    for (node[0] = first[0] & ~(kDim - 1); node[0] <= last[0]; node[0] += kDim)
      for (node[1] = first[1] & ~(kDim - 1); node[1] <= last[1]; node[1] += kDim)
        for (node[2] = first[2] & ~(kDim - 1); node[2] <= last[2]; node[2] += kDim) {
          const auto* leaf = acc.probeConstLeaf(node);
          if (!leaf) {  // one tile value (active or not) over the whole leaf node's extent
            range.take(acc.getValue(node));
            continue;
          }
          openvdb::Coord a, b;
          for (int k = 0; k < 3; ++k) {
            a[k] = std::max(first[k], node[k]) - node[k];
            b[k] = std::min(last[k], node[k] + kDim - 1) - node[k];
          }
          const LeafRanges& ranges = leafRanges_[leafIndex_.find(leaf)->second];
          const bool wholeRows = a[2] == 0 && b[2] == kDim - 1;
          if (wholeRows && a[0] == 0 && b[0] == kDim - 1 && a[1] == 0 && b[1] == kDim - 1) {
            range.take(ranges.whole);
            continue;
          }
          const float* values = leaf->buffer().data();
          for (int i = a[0]; i <= b[0]; ++i)
            for (int j = a[1]; j <= b[1]; ++j)
              range.take(wholeRows ? ranges.row[i * kDim + j] : rangeOf(values + (i * kDim + j) * kDim, a[2], b[2]));
        }
    // The bounds of |samples|: where all have one sign, the least |sample| is the least or
    // the largest sample; with both signs there is no lower bound.
    // The float interpolation rounds within a few ulps of its samples' magnitude.
    constexpr double kRounding = 1e-6;
    const bool negative = range.least < 0, positive = range.largest > 0;
    const float leastMagnitude = negative ? -range.largest : range.least;
    if (!(negative && positive)) lo = std::max(lo, std::min(reach_, double(leastMagnitude) * (1 - kRounding)));
    hi = std::min(hi, double(std::max(range.largest, -range.least)) * (1 + kRounding));
  }

  /// @brief Trilinear sample of the grid at world position x (negative inside); thread-safe.
  /// Where queries come in a row from one block of voxels (a filter tile's), the 8 voxels
  /// around x come from a window, a dense copy of the block's values (ThreadCache::sampleAt):
  /// no tree lookup and no straddling of the grid's leaf nodes, where a third of the samples
  /// took 8 accessor lookups. Measured on bench/run's graded scene with sizes halved (8.5M
  /// samples), 5 interleaved runs: the filter's drawing 0.956 -> 0.907 thread seconds. Either
  /// way the same values (getValue's) and the same interpolation (trilinear).
  double signedDistance(const Vec<3>& x) const { return signedDistance(x, threadCache()); }

 private:
  class ThreadCache;

  /// |signed distance| clamped to the reach.
  double clamped(double signedDistance) const {
    const double d = std::abs(signedDistance);
    return d < reach_ ? d : reach_;
  }

  /// signedDistance(x) through the calling thread's cache.
  double signedDistance(const Vec<3>& x, ThreadCache& cache) const {
    const openvdb::Vec3d ijk(x[0] * invVoxel_, x[1] * invVoxel_, x[2] * invVoxel_);
    // Far away (or NaN): such points are outside.
    if (!(std::abs(ijk[0]) < kFar && std::abs(ijk[1]) < kFar && std::abs(ijk[2]) < kFar))
      return reach_;
    // Coord::floor's std::floor by truncation (|ijk| < kFar): on baseline x86-64, std::floor is
    // a dozen instructions.
    const auto floorOf = [](double t) { return int(t) - int(t < double(int(t))); };
    const openvdb::Coord base(floorOf(ijk[0]), floorOf(ijk[1]), floorOf(ijk[2]));
    const openvdb::Coord key = base + offset_;  // base's voxel in the tree
    // The 8 voxels from base up (one place where they are interpolated: two made the
    // interpolation a call).
    const float* v;
    int dy, dx;  // offsets of y + 1, x + 1 from v
    if ((v = cache.sampleAt(key))) {
      dy = kWindow + 1;
      dx = dy * dy;
    } else {
      // Mostly (7 in 8 per axis) the 8 voxels lie in one leaf node: read them from its buffer,
      // found once, instead of through 8 accessor lookups; else the 8 through the accessor.
      constexpr int kLast = int(LeafNode::DIM) - 1;
      const LeafNode* leaf = (key[0] & kLast) != kLast && (key[1] & kLast) != kLast && (key[2] & kLast) != kLast
                                 ? cache.accessor().probeConstLeaf(key)
                                 : nullptr;
      if (!leaf) {
        float data[2][2][2];
        openvdb::tools::BoxSampler::getValues(data, cache.accessor(), key);
        return trilinear(data, ijk - base.asVec3d());
      }
      v = leaf->buffer().data() + LeafNode::coordToOffset(key);
      dy = int(LeafNode::DIM);
      dx = dy * dy;
    }
    float data[2][2][2] = {{{v[0], v[1]}, {v[dy], v[dy + 1]}}, {{v[dx], v[dx + 1]}, {v[dx + dy], v[dx + dy + 1]}}};
    return trilinear(data, ijk - base.asVec3d());
  }

  /// @brief The trilinear interpolant of the 8 samples d[x][y][z] at the weights w (in [0, 1]):
  /// BoxSampler::trilinearInterpolation's order (z, then y, then x), in double. OpenVDB's rounds
  /// each of its 7 steps to float and back, a chain of 15 dependent conversions and operations
  /// per sample; this one is as exact as its samples (measured on bench/run's graded scene, 11
  /// interleaved runs: the filter's drawing 163 -> 155 thread ms). The file is compiled without
  /// fused multiply-adds (-ffp-contract=off), so that the vector lanes of
  /// windowedDistancesAvx512 round as this does.
  static double trilinear(const float (&d)[2][2][2], const openvdb::Vec3d& w) {
    const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    return lerp(lerp(lerp(d[0][0][0], d[0][0][1], w[2]), lerp(d[0][1][0], d[0][1][1], w[2]), w[1]),
                lerp(lerp(d[1][0][0], d[1][0][1], w[2]), lerp(d[1][1][0], d[1][1][1], w[2]), w[1]), w[0]);
  }

  static constexpr std::size_t kLanes = 8;

#if defined(__x86_64__) && defined(__GNUC__)
// GCC 12's AVX-512 conversion intrinsics start from _mm*_undefined_*(), which it then reports
// as maybe uninitialized (its bug 105593).
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  /// trilinear()'s lerp in 8 lanes.
  [[gnu::target("avx512f,avx512vl"), gnu::always_inline]] static __m512d lerp(__m512d a, __m512d b, __m512d t) {
    return _mm512_add_pd(a, _mm512_mul_pd(_mm512_sub_pd(b, a), t));
  }

  /// @brief distances() of up to 8 points in double lanes when every point lies within the grid's
  /// index range and its voxel's block has a window in the cache: signedDistance's operations
  /// lane by lane (the same floor, window index, samples and trilinear()), so the same values.
  /// Leaves the cache as the scalar queries would: a query whose block has a window changes
  /// nothing in it. @param n 1 to 8 @return false, with nothing written, where some point does
  /// not qualify (its group then goes through signedDistance)
  [[gnu::target("avx512f,avx512vl")]] bool windowedDistancesAvx512(const Vec<3>* x, int n, const ThreadCache& cache,
                                                                   double* out) const {
    static_assert(sizeof(Vec<3>) == 3 * sizeof(double), "points are 3 doubles apart");
    const __mmask8 lanes = __mmask8((1u << n) - 1);
    const __m256i firstCoordinate = _mm256_mullo_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7), _mm256_set1_epi32(3));
    const __m256i one = _mm256_set1_epi32(1);
    __m512d weight[3];
    __m256i block[3];
    __m256i window = _mm256_setzero_si256();  // windowOf(block)
    __m256i sample = _mm256_setzero_si256();  // the sample's index in its window
    for (int a = 0; a < 3; ++a) {
      const __m512d ijk = _mm512_mul_pd(
          _mm512_mask_i32gather_pd(_mm512_setzero_pd(), lanes, _mm256_add_epi32(firstCoordinate, _mm256_set1_epi32(a)),
                                   x[0].c.data(), 8),
          _mm512_set1_pd(invVoxel_));
      if (_mm512_mask_cmp_pd_mask(lanes, _mm512_abs_pd(ijk), _mm512_set1_pd(kFar), _CMP_LT_OQ) != lanes) return false;
      // floorOf: the truncation, less one where it rounded up.
      const __m256i truncated = _mm512_cvttpd_epi32(ijk);
      const __mmask8 roundedUp = _mm512_cmp_pd_mask(ijk, _mm512_cvtepi32_pd(truncated), _CMP_LT_OQ);
      const __m256i base = _mm256_mask_sub_epi32(truncated, roundedUp, truncated, one);
      weight[a] = _mm512_sub_pd(ijk, _mm512_cvtepi32_pd(base));
      const __m256i key = _mm256_add_epi32(base, _mm256_set1_epi32(offset_[a]));
      block[a] = _mm256_srai_epi32(key, kWindowShift);
      window = _mm256_or_si256(window, _mm256_slli_epi32(_mm256_and_si256(block[a], one), a));
      sample = _mm256_add_epi32(_mm256_mullo_epi32(sample, _mm256_set1_epi32(kWindowSide)),
                                _mm256_sub_epi32(key, _mm256_slli_epi32(block[a], kWindowShift)));
    }
    // Every point's block must be the one its window holds.
    for (int a = 0; a < 3; ++a) {
      const __m256i held =
          _mm256_permutexvar_epi32(window, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cache.blocks(a))));
      if (_mm256_mask_cmpneq_epi32_mask(lanes, held, block[a]) != 0) return false;
    }
    sample = _mm256_add_epi32(sample, _mm256_mullo_epi32(window, _mm256_set1_epi32(kWindowValues)));
    // The 8 samples from the voxel up, as signedDistance's data[x][y][z].
    __m512d d[2][2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) {
          const __m256i at = _mm256_add_epi32(sample, _mm256_set1_epi32((i * kWindowSide + j) * kWindowSide + k));
          d[i][j][k] = _mm512_cvtps_pd(_mm256_mmask_i32gather_ps(_mm256_setzero_ps(), lanes, at, cache.values(), 4));
        }
    const __m512d value =
        lerp(lerp(lerp(d[0][0][0], d[0][0][1], weight[2]), lerp(d[0][1][0], d[0][1][1], weight[2]), weight[1]),
             lerp(lerp(d[1][0][0], d[1][0][1], weight[2]), lerp(d[1][1][0], d[1][1][1], weight[2]), weight[1]), weight[0]);
    // clamped(): |value| < reach ? |value| : reach, which is minpd's rule.
    _mm512_mask_storeu_pd(out, lanes, _mm512_min_pd(_mm512_abs_pd(value), _mm512_set1_pd(reach_)));
    return true;
  }
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

 private:
  using Accessor = openvdb::tree::ValueAccessor<const FloatTree, false>;
  using LeafNode = FloatTree::LeafNodeType;
  static constexpr int kDim = int(LeafNode::DIM);
  static constexpr int kRows = kDim * kDim;  ///< a leaf node's rows along z

  /// The least and the largest of some samples (signed).
  struct SampleRange {
    float least = std::numeric_limits<float>::infinity();
    float largest = -std::numeric_limits<float>::infinity();
    void take(float v) {
      least = std::min(least, v);
      largest = std::max(largest, v);
    }
    void take(const SampleRange& r) {
      least = std::min(least, r.least);
      largest = std::max(largest, r.largest);
    }
  };
  /// The range of row[first..last].
  static SampleRange rangeOf(const float* row, int first, int last) {
    float least = row[first], largest = row[first];
    for (int l = first + 1; l <= last; ++l) {
      least = row[l] < least ? row[l] : least;
      largest = row[l] > largest ? row[l] : largest;
    }
    return {least, largest};
  }
  /// A leaf node's sample ranges: of each row along z (x-major, as its buffer) and of the whole.
  struct LeafRanges {
    std::array<SampleRange, kRows> row;
    SampleRange whole;
  };
  /// A window's block side in voxels: a multiple of the leaf nodes' (its copy reads whole ones).
  static constexpr int kWindow = 2 * int(LeafNode::DIM);
  static_assert(kIndexOffsetStep % kWindow == 0, "offsets keep the windows' partition of the band");
  static constexpr int kWindowShift = 1 + int(LeafNode::LOG2DIM);

  /// A window: the voxel values of a block of kWindow^3 voxels and one layer beyond on each
  /// axis's upper side, x-major (as the leaf nodes' buffers).
  static constexpr int kWindowSide = kWindow + 1;
  static constexpr int kWindowValues = kWindowSide * kWindowSide * kWindowSide;

  /// A thread's accessor of this grid and its windows: the accessor caches the nodes of its last
  /// lookups (the generator's queries come tile by tile, mostly from nodes just visited;
  /// measured: a fresh accessor per call made distance() 18% of a graded scene's time).
  /// Non-registered: no locking.
  class ThreadCache {
   public:
    explicit ThreadCache(const FloatTree& tree) : accessor_(tree) {
      for (auto& axis : blocks_) axis.fill(std::numeric_limits<std::int32_t>::min());
    }
    const Accessor& accessor() const { return accessor_; }

    /// The window of a block of kWindow^3 voxels (block = voxel >> kWindowShift): one of 8, by
    /// the parity of the block's coordinates, so that a filter tile's queries (a block or two
    /// across) never evict each other.
    static int windowOf(const openvdb::Coord& block) {
      return (block[0] & 1) | (block[1] & 1) << 1 | (block[2] & 1) << 2;
    }
    /// The windows' values, window w's from w * kWindowValues.
    const float* values() const { return values_.data(); }
    /// Axis a of the blocks the 8 windows hold (INT32_MIN: none).
    const std::int32_t* blocks(int a) const { return blocks_[std::size_t(a)].data(); }

    /// The window value at voxel c (its 2^3 neighbours above lie in the same window), or
    /// nullptr where c's block has no window yet: a window is made for the kQueriesBeforeWindow-th
    /// query in a row from its block. Scattered queries (the octree's: a few per block, then
    /// elsewhere) would make windows read a few times each (measured: the octree 20% slower);
    /// a filter tile's make thousands per block.
    const float* sampleAt(const openvdb::Coord& c) {
      const openvdb::Coord block(c[0] >> kWindowShift, c[1] >> kWindowShift, c[2] >> kWindowShift);
      const int w = windowOf(block);
      if (blocks_[0][w] != block[0] || blocks_[1][w] != block[1] || blocks_[2][w] != block[2]) {
        if (block != lastMiss_) {
          lastMiss_ = block;
          missesInRow_ = 0;
        }
        if (++missesInRow_ < kQueriesBeforeWindow) return nullptr;
        fill(w, block);
      }
      const int i = c[0] - block[0] * kWindow, j = c[1] - block[1] * kWindow, k = c[2] - block[2] * kWindow;
      return values_.data() + std::size_t(w) * kWindowValues + (i * kWindowSide + j) * kWindowSide + k;
    }

   private:
    /// Copy the block's values and the layer beyond into window w: the leaf nodes' buffers where
    /// the tree has leaf nodes, else the one value (a tile's or the background) of the node's extent.
    void fill(int w, const openvdb::Coord& block) {
      constexpr int kSide = kWindowSide, kDim = int(LeafNode::DIM);
      for (int a = 0; a < 3; ++a) blocks_[std::size_t(a)][std::size_t(w)] = block[a];
      values_.resize(std::size_t(8) * kWindowValues);
      float* const window = values_.data() + std::size_t(w) * kWindowValues;
      const openvdb::Coord origin(block[0] * kWindow, block[1] * kWindow, block[2] * kWindow);
      // Along an axis, the leaf nodes before kNodes - 1 cover the block, the last gives the
      // layer beyond (1 voxel).
      constexpr int kNodes = kWindow / kDim + 1;
      for (int a = 0; a < kNodes; ++a)
        for (int b = 0; b < kNodes; ++b)
          for (int c = 0; c < kNodes; ++c) {
            const openvdb::Coord node = origin.offsetBy(a * kDim, b * kDim, c * kDim);
            const int ni = a < kNodes - 1 ? kDim : 1, nj = b < kNodes - 1 ? kDim : 1, nk = c < kNodes - 1 ? kDim : 1;
            float* out = window + (a * kDim * kSide + b * kDim) * kSide + c * kDim;
            if (const LeafNode* leaf = accessor_.probeConstLeaf(node)) {
              const float* in = leaf->buffer().data();
              for (int i = 0; i < ni; ++i)
                for (int j = 0; j < nj; ++j)
                  std::copy_n(in + (i * kDim + j) * kDim, nk, out + (i * kSide + j) * kSide);
            } else {
              const float value = accessor_.getValue(node);
              for (int i = 0; i < ni; ++i)
                for (int j = 0; j < nj; ++j) std::fill_n(out + (i * kSide + j) * kSide, nk, value);
            }
          }
    }

    Accessor accessor_;
    std::vector<float> values_;  ///< the 8 windows' values (allocated at the first window)
    std::array<std::array<std::int32_t, 8>, 3> blocks_;  ///< by axis, then window
    static constexpr int kQueriesBeforeWindow = 4;
    openvdb::Coord lastMiss_{std::numeric_limits<int>::min()};  ///< the block of the last query without a window
    int missesInRow_ = 0;  ///< queries in a row from lastMiss_
  };

  /// The calling thread's cache for this grid: kept per thread for the grid of the thread's
  /// last query, by id, so that a grid made at the address of a destroyed one never reads its
  /// nodes.
  ThreadCache& threadCache() const {
    struct Slot {
      std::uint64_t id = 0;
      std::optional<ThreadCache> cache;
    };
    thread_local Slot slot;
    if (slot.id != id_) {
      slot.cache.emplace(*tree_);
      slot.id = id_;
    }
    return *slot.cache;
  }
  const Accessor& accessor() const { return threadCache().accessor(); }
  static std::uint64_t nextId() {
    static std::atomic<std::uint64_t> last{0};
    return ++last;
  }

  /// Index coordinates beyond this (or NaN) are not read: Coord is int32, stay clear of overflow.
  static constexpr double kFar = 1e9;
  static constexpr double kMostLeafNodes = 512;
  /// Boxes below this side (voxels) keep the default bounds: within a few voxels of it the
  /// stencil gains little and costs a scan per box (measured on bench/run's graded scene: 2
  /// voxels made the octree 9% slower and the filter no faster than 4; all boxes, 60% slower).
  static constexpr double kLeastStencilVoxels = 4;

  FloatGrid::ConstPtr grid_;
  const FloatTree* tree_;
  double invVoxel_;
  openvdb::Coord offset_;  ///< the index of world point (0,0,0)
  double reach_;
  std::uint64_t id_;  ///< unique over the process's grids (never 0)
  /// The leaf nodes' sample ranges (a quarter of the grid's memory): a box's stencil reads a
  /// range per leaf node or row it covers whole (the octree's larger boxes cover hundreds of
  /// nodes, its smaller ones mostly rows) instead of their samples. Measured on a graded
  /// scene with a band 46 voxels wide, where the octree's boxes take 178k leaf nodes' samples
  /// (4k of them whole): its octree phase 0.045 -> 0.022 s; bench/run's graded scene, halved:
  /// the boundary phase 0.129 -> 0.102 s (its patches' bounds), 5 and 3 interleaved runs.
  std::vector<LeafRanges> leafRanges_;
  std::unordered_map<const LeafNode*, std::uint32_t> leafIndex_;  ///< of leafRanges_
};

/// Sphere level set. createLevelSetSphere ignores spheres below 1.5 voxels of radius (Nyquist);
/// those are rasterized directly so that the grid still sees them (as well as it can).
FloatGrid::Ptr sphereLevelSet(const CsgNode<3>& n, float voxelSize, float halfWidth) {
  const float r = static_cast<float>(n.radius);
  const openvdb::Vec3f c(float(n.center[0]), float(n.center[1]), float(n.center[2]));
  if (r / voxelSize >= 1.5f)
    return openvdb::tools::createLevelSetSphere<FloatGrid>(r, c, voxelSize, halfWidth);

  FloatGrid::Ptr grid = openvdb::createLevelSet<FloatGrid>(voxelSize, halfWidth);
  const float band = voxelSize * halfWidth;
  auto acc = grid->getAccessor();
  openvdb::Coord lo, hi;
  for (int i = 0; i < 3; ++i) {
    lo[i] = int(std::floor((c[i] - r - band) / voxelSize));
    hi[i] = int(std::ceil((c[i] + r + band) / voxelSize));
  }
  openvdb::Coord ijk;
  for (ijk[0] = lo[0]; ijk[0] <= hi[0]; ++ijk[0])
    for (ijk[1] = lo[1]; ijk[1] <= hi[1]; ++ijk[1])
      for (ijk[2] = lo[2]; ijk[2] <= hi[2]; ++ijk[2]) {
        const Vec<3> p{{ijk[0] * double(voxelSize), ijk[1] * double(voxelSize),
                        ijk[2] * double(voxelSize)}};
        const float d = float(primitiveSignedDistance(n, p));
        if (std::abs(d) < band) acc.setValue(ijk, d);
      }
  openvdb::tools::signedFloodFill(grid->tree());
  return grid;
}

/// Box level set: exact signed distances at the voxels within the band, visited slab by slab
/// (work proportional to the band's volume, not the box's), then signs into the tiles. Same
/// result as tools::createLevelSetBox, without its mesh conversion (several times slower).
FloatGrid::Ptr boxLevelSet(const CsgNode<3>& n, float voxelSize, float halfWidth) {
  FloatGrid::Ptr grid = openvdb::createLevelSet<FloatGrid>(voxelSize, halfWidth);
  const float band = grid->background();
  const double h = voxelSize, w = band;
  const AABB<3>& b = n.box;
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] = int(std::floor((b.lo[k] - w) / h));
    hi[k] = int(std::ceil((b.hi[k] + w) / h));
  }
  // k ranges of the band around the two z faces, merged when they overlap.
  const int z0a = lo[2], z0b = int(std::ceil((b.lo[2] + w) / h));
  const int z1a = std::max(z0b + 1, int(std::floor((b.hi[2] - w) / h))), z1b = hi[2];

  tbb::enumerable_thread_specific<FloatTree> pool(grid->tree());
  tbb::parallel_for(tbb::blocked_range<int>(lo[0], hi[0] + 1, 8), [&](const tbb::blocked_range<int>& r) {
    FloatTree& tree = pool.local();
    openvdb::tree::ValueAccessor<FloatTree, false> acc(tree);
    openvdb::Coord ijk;
    auto visit = [&](int k) {
      ijk[2] = k;
      const Vec<3> p{{ijk[0] * h, ijk[1] * h, k * h}};
      const double d = primitiveSignedDistance(n, p);
      if (std::abs(d) < w) acc.setValue(ijk, float(d));
    };
    for (ijk[0] = r.begin(); ijk[0] != r.end(); ++ijk[0]) {
      const double x = ijk[0] * h;
      for (ijk[1] = lo[1]; ijk[1] <= hi[1]; ++ijk[1]) {
        const double y = ijk[1] * h;
        const bool deep = x >= b.lo[0] + w && x <= b.hi[0] - w && y >= b.lo[1] + w && y <= b.hi[1] - w;
        if (!deep) {
          for (int k = lo[2]; k <= hi[2]; ++k) visit(k);
        } else {
          for (int k = z0a; k <= z0b; ++k) visit(k);
          for (int k = z1a; k <= z1b; ++k) visit(k);
        }
      }
    }
  });
  for (FloatTree& t : pool) grid->tree().merge(t, openvdb::MERGE_ACTIVE_STATES);
  openvdb::tools::signedFloodFill(grid->tree());
  return grid;
}

/// The closed domain is signedBound <= 0 while OpenVDB's inside is value < 0: exact zeros (voxel
/// centers on a surface) are made inside. Otherwise two boxes that touch along a voxel plane would
/// leave a spurious surface between them in their union.
void closeZeros(FloatGrid& grid) {
  const float inside = -std::numeric_limits<float>::min();
  openvdb::tree::LeafManager<FloatTree> leaves(grid.tree());
  leaves.foreach([inside](FloatTree::LeafNodeType& leaf, size_t) {
    for (auto it = leaf.beginValueAll(); it; ++it)
      if (*it == 0.0f) it.setValue(inside);
  });
}

/// Level set of a CSG node (the band is exact for primitives, min/max-combined for operators).
FloatGrid::Ptr nodeLevelSet(const CsgNode<3>& n, float voxelSize, float halfWidth) {
  switch (n.op) {
    case CsgOp::Sphere:
      return sphereLevelSet(n, voxelSize, halfWidth);
    case CsgOp::Box:
      return boxLevelSet(n, voxelSize, halfWidth);
    case CsgOp::Union:
    case CsgOp::Intersection:
    case CsgOp::Difference: {
      if (n.children.empty()) throw std::invalid_argument("CSG operator without operands");
      FloatGrid::Ptr acc = nodeLevelSet(n.children.front(), voxelSize, halfWidth);
      for (size_t i = 1; i < n.children.size(); ++i) {
        FloatGrid::Ptr b = nodeLevelSet(n.children[i], voxelSize, halfWidth);
        // In-place operations: the result goes to *acc, *b is consumed (left empty).
        if (n.op == CsgOp::Union)
          openvdb::tools::csgUnion(*acc, *b);
        else if (n.op == CsgOp::Intersection)
          openvdb::tools::csgIntersection(*acc, *b);
        else
          openvdb::tools::csgDifference(*acc, *b);
      }
      return acc;
    }
  }
  throw std::invalid_argument("unknown CSG node");
}


// ---------------------------------------------------------------------------------------------
// Rebuild: dual contouring of the CSG grid's sign changes with the analytic CSG's crossings and
// normals, then unsigned distances to that mesh, signed by the CSG grid.

/// Value and gradient of a CSG expression: the min/max of exact primitive distances that
/// CsgDomain::signedBound computes, with the gradient of the primitive that is active at x.
struct ValueGrad {
  double value = 0;
  Vec<3> grad;
};

ValueGrad primitiveValueGrad(const CsgNode<3>& p, const Vec<3>& x) {
  ValueGrad r;
  if (p.op == CsgOp::Sphere) {
    const Vec<3> d = x - p.center;
    const double len = norm(d);
    r.value = len - p.radius;
    r.grad = len > 0 ? (1.0 / len) * d : Vec<3>{};
    return r;
  }
  // Box, as in csg_tree.cpp: outside the Euclidean distance, inside minus the nearest face's.
  double outside = 0, inside = -std::numeric_limits<double>::infinity();
  int axis = 0;
  double side = 1;
  Vec<3> excess;
  for (int i = 0; i < 3; ++i) {
    const double below = p.box.lo[i] - x[i], above = x[i] - p.box.hi[i];
    const double d = std::max(below, above);
    if (d > 0) {
      outside += d * d;
      excess[i] = above >= below ? d : -d;
    }
    if (d > inside) {
      inside = d;
      axis = i;
      side = above >= below ? 1 : -1;
    }
  }
  if (outside > 0) {
    const double len = std::sqrt(outside);
    r.value = len;
    r.grad = (1.0 / len) * excess;
  } else {
    r.value = std::min(inside, 0.0);
    r.grad[axis] = side;
  }
  return r;
}

ValueGrad nodeValueGrad(const CsgNode<3>& n, const Vec<3>& x) {
  switch (n.op) {
    case CsgOp::Box:
    case CsgOp::Sphere:
      return primitiveValueGrad(n, x);
    case CsgOp::Union:
    case CsgOp::Intersection: {
      ValueGrad best = nodeValueGrad(n.children.front(), x);
      for (size_t i = 1; i < n.children.size(); ++i) {
        const ValueGrad c = nodeValueGrad(n.children[i], x);
        if (n.op == CsgOp::Union ? c.value < best.value : c.value > best.value) best = c;
      }
      return best;
    }
    case CsgOp::Difference: {
      ValueGrad best = nodeValueGrad(n.children.front(), x);
      for (size_t i = 1; i < n.children.size(); ++i) {
        ValueGrad c = nodeValueGrad(n.children[i], x);
        if (-c.value > best.value) best = {-c.value, -1.0 * c.grad};
      }
      return best;
    }
  }
  return {};
}

/// Where the closed domain (signedBound <= 0) is left along the segment a -> b, as a fraction of
/// the segment; fa, fb = signedBound at a, b, on opposite sides. Illinois regula falsi.
double crossingFraction(const CsgDomain<3>& dom, const Vec<3>& a, const Vec<3>& b, double fa,
                        double fb) {
  const bool insideA = fa <= 0;
  double ta = 0, tb = 1;
  int lastMoved = 0;
  for (int it = 0; it < 60 && tb - ta > 1e-10; ++it) {
    double t = fa != fb ? (ta * fb - tb * fa) / (fb - fa) : 0.5 * (ta + tb);
    if (!(t > ta && t < tb)) t = 0.5 * (ta + tb);
    const double f = dom.signedBound(a + t * (b - a));
    if ((f <= 0) == insideA) {
      ta = t;
      fa = f;
      if (lastMoved == -1) fb *= 0.5;
      lastMoved = -1;
    } else {
      tb = t;
      fb = f;
      if (lastMoved == 1) fa *= 0.5;
      lastMoved = 1;
    }
  }
  return 0.5 * (ta + tb);
}

/// A grid edge from voxel v to v + e_axis across which the CSG grid's sign changes, with the
/// exact crossing point (index space) and the CSG's unit normal there.
struct Crossing {
  openvdb::Coord v;
  int axis;
  openvdb::Vec3d p;
  openvdb::Vec3d n;
};

/// Quadratic error function of one cell (coordinates relative to the cell's min corner).
struct CellQef {
  openvdb::Coord c;
  double ata[3][3] = {};
  double atb[3] = {};
  double mass[3] = {};
  int count = 0;
};

/// Eigen-decomposition of a symmetric 3x3 matrix (cyclic Jacobi): a = v diag(d) v^T.
void symmetricEigen(double a[3][3], double v[3][3], double d[3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v[i][j] = i == j;
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
    if (off <= 1e-30 * diag || off == 0) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0) continue;
        const double theta = (a[q][q] - a[p][p]) / (2 * a[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < 3; ++i) d[i] = a[i][i];
}

/// The cell's vertex: the QEF minimizer closest to the crossings' mass point, with directions of
/// small curvature (eigenvalues below 5% of the largest) left at the mass point, as in dual
/// contouring. Sharp edges and corners come out exactly; smooth parts near the mass point.
openvdb::Vec3d solveCell(const CellQef& q) {
  const double inv = 1.0 / q.count;
  const double m[3] = {q.mass[0] * inv, q.mass[1] * inv, q.mass[2] * inv};
  double a[3][3], v[3][3], d[3], r[3];
  for (int i = 0; i < 3; ++i) {
    r[i] = q.atb[i];
    for (int j = 0; j < 3; ++j) {
      a[i][j] = q.ata[i][j];
      r[i] -= q.ata[i][j] * m[j];
    }
  }
  symmetricEigen(a, v, d);
  const double dmax = std::max({d[0], d[1], d[2]});
  double x[3] = {m[0], m[1], m[2]};
  if (dmax > 0) {
    for (int k = 0; k < 3; ++k) {
      if (d[k] < 0.05 * dmax) continue;
      const double proj = (v[0][k] * r[0] + v[1][k] * r[1] + v[2][k] * r[2]) / d[k];
      for (int i = 0; i < 3; ++i) x[i] += proj * v[i][k];
    }
  }
  // A vertex far from its cell means an ill-conditioned QEF: keep the mass point then.
  for (int i = 0; i < 3; ++i)
    if (!(x[i] >= -0.5 && x[i] <= 1.5)) return openvdb::Vec3d(m[0], m[1], m[2]) + q.c.asVec3d();
  return openvdb::Vec3d(x[0], x[1], x[2]) + q.c.asVec3d();
}

/// The boundary as dual contouring meshes it: index-space points and quads (vertex order around
/// each quad).
struct BoundaryMesh {
  std::vector<openvdb::Vec3d> points;
  std::vector<openvdb::Vec4I> quads;
};

/// @brief Replace the quads of flat axis-aligned faces by rectangles of up to 2 x 2 of them. On a
/// face perpendicular to an axis, away from its edges, each cell's vertex is the mass point of its
/// crossings: the cell's center across, the plane along the axis; the quad of the lattice edge at
/// (i, j) is then the unit square around (i, j) in that plane. The union of the squares is the
/// union of the rectangles, so the distances to the mesh are the same (to the crossings' 1e-10
/// voxel), and meshToVolume, whose cost grows with the polygons a voxel sees, is faster.
/// Larger rectangles would be faster still (0.56 -> 0.19 s for a cube with one polygon a face
/// instead of 75 x 75), but with 3 x 3 and more meshToVolume (OpenVDB 10) missed the rectangle
/// for some voxels two layers off the face and took a neighbouring square instead (distances 0.06
/// voxel too large in Voxelize.BoxCornersAndEdgesStaySharp); 2 x 2 gives the same grid as none.
/// @param crossings the sign-changing edges, one per quad of mesh (same order)
void mergeFlatQuads(const std::vector<Crossing>& crossings, BoundaryMesh& mesh) {
  constexpr double kFlat = 1e-6;  // voxels: far above the crossings' accuracy, far below anything seen
  struct Square {
    int axis;
    std::int64_t plane;  // the plane's position in units of kFlat / 2, for grouping
    int i, j;            // the edge's coordinates across the axis (axis + 1, axis + 2)
    std::size_t quad;
  };
  std::vector<Square> squares;
  std::vector<bool> merged(mesh.quads.size(), false);
  for (std::size_t e = 0; e < mesh.quads.size(); ++e) {
    const Crossing& x = crossings[e];
    const int a = x.axis, b = (a + 1) % 3, c = (a + 2) % 3;
    const openvdb::Vec4I& q = mesh.quads[e];
    const double plane = mesh.points[q[0]][a];
    // The cells around the edge, in quad order: v, v - e_b, v - e_b - e_c, v - e_c.
    const double centreB[4] = {x.v[b] + 0.5, x.v[b] - 0.5, x.v[b] - 0.5, x.v[b] + 0.5};
    const double centreC[4] = {x.v[c] + 0.5, x.v[c] + 0.5, x.v[c] - 0.5, x.v[c] - 0.5};
    bool square = true;
    for (int k = 0; k < 4 && square; ++k) {
      const openvdb::Vec3d& p = mesh.points[q[k]];
      square = std::abs(p[a] - plane) <= kFlat && std::abs(p[b] - centreB[k]) <= kFlat &&
               std::abs(p[c] - centreC[k]) <= kFlat;
    }
    if (square) squares.push_back({a, std::llround(plane / (0.5 * kFlat)), x.v[b], x.v[c], e});
  }
  // By plane, then row by row.
  const auto order = [](const Square& x, const Square& y) {
    return std::tie(x.axis, x.plane, x.j, x.i) < std::tie(y.axis, y.plane, y.j, y.i);
  };
  std::sort(squares.begin(), squares.end(), order);
  std::vector<openvdb::Vec4I> kept;
  std::vector<bool> used(squares.size(), false);
  const std::size_t none = squares.size();
  for (std::size_t k = 0; k < squares.size(); ++k) {
    if (used[k]) continue;
    const Square& s = squares[k];
    // The unused square (di, dj) squares away from s, or none.
    auto unusedAt = [&](int di, int dj) {
      const Square key{s.axis, s.plane, s.i + di, s.j + dj, 0};
      const auto it = std::lower_bound(squares.begin() + std::ptrdiff_t(k), squares.end(), key, order);
      const bool hit = it != squares.end() && !order(key, *it) && !used[std::size_t(it - squares.begin())];
      return hit ? std::size_t(it - squares.begin()) : none;
    };
    // Rightwards first, then the row above when it is as wide.
    const std::size_t right = unusedAt(1, 0), up = unusedAt(0, 1);
    const std::size_t upRight = right != none && up != none ? unusedAt(1, 1) : none;
    const int width = right != none ? 2 : 1;
    const int height = up != none && (width == 1 || upRight != none) ? 2 : 1;
    if (width == 1 && height == 1) continue;  // a lone square stays as it is
    for (const std::size_t m : {k, width == 2 ? right : none, height == 2 ? up : none,
                                width == 2 && height == 2 ? upRight : none})
      if (m != none) {
        used[m] = true;
        merged[squares[m].quad] = true;
      }
    const int a = s.axis, b = (a + 1) % 3, c = (a + 2) % 3;
    const double plane = mesh.points[mesh.quads[s.quad][0]][a];
    const double b0 = s.i - 0.5, b1 = s.i + width - 0.5, c0 = s.j - 0.5, c1 = s.j + height - 0.5;
    const openvdb::Index32 first = openvdb::Index32(mesh.points.size());
    for (const auto& [u, v] : {std::pair{b1, c1}, std::pair{b0, c1}, std::pair{b0, c0}, std::pair{b1, c0}}) {
      openvdb::Vec3d p;
      p[a] = plane;
      p[b] = u;
      p[c] = v;
      mesh.points.push_back(p);
    }
    kept.push_back(openvdb::Vec4I(first, first + 1, first + 2, first + 3));
  }
  for (std::size_t e = 0; e < mesh.quads.size(); ++e)
    if (!merged[e]) kept.push_back(mesh.quads[e]);
  mesh.quads = std::move(kept);
}

/// Dual contouring of the sign changes of `sdf` (the CSG level set of `domain`, voxel size h) with
/// the analytic CSG's crossings and normals. See the file comment.
BoundaryMesh contourBoundary(const CsgDomain<3>& domain, const FloatGrid& sdf, double h) {
  const FloatTree& signTree = sdf.constTree();

  // 1. Sign-changing edges, with exact crossings and normals (in parallel over leaves).
  tbb::enumerable_thread_specific<std::vector<Crossing>> found;
  openvdb::tree::LeafManager<const FloatTree> sdfLeaves(signTree);
  tbb::parallel_for(sdfLeaves.leafRange(), [&](const auto& range) {
    std::vector<Crossing>& out = found.local();
    openvdb::tree::ValueAccessor<const FloatTree, false> acc(signTree);
    auto addEdge = [&](const openvdb::Coord& v, int axis, float g0, float g1) {
      openvdb::Coord u = v;
      u[axis] += 1;
      const Vec<3> a{{v[0] * h, v[1] * h, v[2] * h}}, b{{u[0] * h, u[1] * h, u[2] * h}};
      const double fa = domain.signedBound(a), fb = domain.signedBound(b);
      // The grid's sign is the analytic one up to float rounding right at the surface.
      const double t = (fa <= 0) != (fb <= 0) ? crossingFraction(domain, a, b, fa, fb)
                                               : double(g0) / (double(g0) - double(g1));
      Crossing c;
      c.v = v;
      c.axis = axis;
      c.p = v.asVec3d();
      c.p[axis] += t;
      const ValueGrad vg = nodeValueGrad(domain.root(), a + t * (b - a));
      const double len = norm(vg.grad);
      c.n = len > 0 ? openvdb::Vec3d(vg.grad[0], vg.grad[1], vg.grad[2]) / len
                    : openvdb::Vec3d(0, 0, 0);
      out.push_back(c);
    };
    for (auto leaf = range.begin(); leaf; ++leaf) {
      for (auto it = leaf->cbeginValueOn(); it; ++it) {
        const openvdb::Coord v = it.getCoord();
        const float g = *it;
        for (int axis = 0; axis < 3; ++axis) {
          openvdb::Coord u = v;
          u[axis] += 1;
          const float gu = acc.getValue(u);
          if ((g < 0) != (gu < 0)) addEdge(v, axis, g, gu);
          // Edges to an inactive voxel behind: counted here, not from there.
          u[axis] -= 2;
          if (!acc.isValueOn(u)) {
            const float gb = acc.getValue(u);
            if ((g < 0) != (gb < 0)) addEdge(u, axis, gb, g);
          }
        }
      }
    }
  });
  std::vector<Crossing> crossings;
  for (auto& part : found) crossings.insert(crossings.end(), part.begin(), part.end());
  found.clear();
  // Deterministic mesh whatever the threads did (the keys are distinct).
  tbb::parallel_sort(crossings.begin(), crossings.end(), [](const Crossing& x, const Crossing& y) {
    return x.v < y.v || (x.v == y.v && x.axis < y.axis);
  });

  // 2. The four cells around each edge accumulate its plane; one vertex per cell. The cells'
  // references sorted by (cell, edge): a cell's run sums its edges in their order, the cells in
  // parallel (measured: a serial hash map of the cells took half the contouring).
  struct CellRef {
    openvdb::Coord cell;
    std::uint32_t edge;
    std::uint32_t corner;  ///< the cell's place in the edge's quad
    bool operator<(const CellRef& o) const { return cell < o.cell || (cell == o.cell && edge < o.edge); }
  };
  std::vector<CellRef> refs(4 * crossings.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, crossings.size()), [&](const auto& r) {
    for (size_t e = r.begin(); e != r.end(); ++e) {
      const Crossing& x = crossings[e];
      const int b = (x.axis + 1) % 3, c = (x.axis + 2) % 3;
      openvdb::Coord around[4] = {x.v, x.v, x.v, x.v};
      around[1][b] -= 1;
      around[2][b] -= 1;
      around[2][c] -= 1;
      around[3][c] -= 1;
      for (std::uint32_t k = 0; k < 4; ++k) refs[4 * e + k] = {around[k], std::uint32_t(e), k};
    }
  });
  tbb::parallel_sort(refs.begin(), refs.end());
  std::vector<std::size_t> runStart;  // of each cell in refs
  for (std::size_t i = 0; i < refs.size(); ++i)
    if (i == 0 || refs[i].cell != refs[i - 1].cell) runStart.push_back(i);
  runStart.push_back(refs.size());
  const std::size_t cellCount = runStart.size() - 1;
  std::vector<openvdb::Vec4I> quads(crossings.size());
  std::vector<openvdb::Vec3d> points(cellCount);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cellCount), [&](const auto& r) {
    for (size_t n = r.begin(); n != r.end(); ++n) {
      CellQef q;
      q.c = refs[runStart[n]].cell;
      for (std::size_t i = runStart[n]; i < runStart[n + 1]; ++i) {
        const Crossing& x = crossings[refs[i].edge];
        const openvdb::Vec3d p = x.p - q.c.asVec3d();
        const double np = x.n.dot(p);
        for (int a = 0; a < 3; ++a) {
          q.mass[a] += p[a];
          q.atb[a] += x.n[a] * np;
          for (int b = 0; b < 3; ++b) q.ata[a][b] += x.n[a] * x.n[b];
        }
        ++q.count;
        quads[refs[i].edge][refs[i].corner] = openvdb::Index32(n);
      }
      points[n] = solveCell(q);
    }
  });
  BoundaryMesh mesh{std::move(points), std::move(quads)};
  mergeFlatQuads(crossings, mesh);
  return mesh;
}

/// The band of the CSG level sets that give the mesh and the signs: only the voxels at the surface
/// are read (the signs deeper are those of the flood-filled tiles).
constexpr float kSignBandVoxels = 3;

/// Euclidean narrow band around the boundary of `domain`, `interiorWidth` voxels deep inside and
/// `exteriorWidth` outside, whose CSG level set (right signs, distances only near the surface) is
/// `sdf`. See the file comment.
FloatGrid::Ptr rebuildBand(const CsgDomain<3>& domain, const FloatGrid& sdf,
                           const openvdb::math::Transform& xform, float interiorWidth, float exteriorWidth) {
  namespace vt = openvdb::tools;
  const FloatTree& signTree = sdf.constTree();
  const BoundaryMesh boundary = contourBoundary(domain, sdf, xform.voxelSize()[0]);

  // 3. Exact distances to the mesh (index-space points), signs from the CSG grid. Signed, so that
  // the band can be deep inside and thin outside: meshToVolume's own sign (enclosed cavities
  // filled in) decides only which width a voxel gets, a cavity's voxels the interior one. Kept
  // as they are: no renormalization (the magnitudes stay the unsigned distances) and no removal
  // of the voxels it finds inside on both sides of the mesh (a cavity's surface).
  vt::QuadAndTriangleDataAdapter<openvdb::Vec3d, openvdb::Vec4I> mesh(boundary.points, boundary.quads);
  FloatGrid::Ptr grid = vt::meshToVolume<FloatGrid>(
      mesh, xform, exteriorWidth, interiorWidth, vt::DISABLE_RENORMALIZATION | vt::DISABLE_INTERSECTING_VOXEL_REMOVAL);
  openvdb::tree::LeafManager<FloatTree> leaves(grid->tree());
  leaves.foreach([&signTree](FloatTree::LeafNodeType& leaf, size_t) {
    openvdb::tree::ValueAccessor<const FloatTree, false> acc(signTree);
    for (auto it = leaf.beginValueAll(); it; ++it) {
      const float v = std::abs(*it);
      it.setValue(acc.getValue(it.getCoord()) < 0 ? -v : v);
    }
  });
  const float voxel = float(xform.voxelSize()[0]);
  vt::signedFloodFillWithValues(grid->tree(), exteriorWidth * voxel, -interiorWidth * voxel);
  return grid;
}

/// @brief The analytic band's grid (VoxelizeMethod::Analytic) from its blocks (voxelize.cpp's
/// analyticBandBlocks), each block a leaf node at its origin plus `offset`, a chunk at a time (each
/// freed once its leaf nodes are made); the inactive values beyond the leaf nodes flood-filled by
/// sign. No mesh and no meshToVolume: bench/run's graded scene (box minus sphere, 8-voxel band)
/// takes 0.47 s with them and 0.10 s without.
FloatGrid::Ptr gridOfBlocks(BandChunks& chunks, const openvdb::Coord& offset, float inside, float outside) {
  using Leaf = FloatTree::LeafNodeType;
  static_assert(int(Leaf::DIM) == BandBlock::kSide && int(Leaf::SIZE) == BandBlock::kVoxels,
                "a block is a leaf node");
  FloatGrid::Ptr grid = FloatGrid::create(outside);
  std::vector<Leaf*> leaves;
  for (std::vector<BandBlock>& blocks : chunks) {
    leaves.assign(blocks.size(), nullptr);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks.size()), [&](const auto& r) {
      for (std::size_t b = r.begin(); b != r.end(); ++b) {
        const BandBlock& block = blocks[b];
        auto leaf = std::make_unique<Leaf>(
            openvdb::Coord(block.origin[0], block.origin[1], block.origin[2]) + offset, outside);
        std::copy(block.values.begin(), block.values.end(), leaf->buffer().data());
        Leaf::NodeMaskType mask;
        for (std::size_t w = 0; w < block.active.size(); ++w)
          mask.getWord<std::uint64_t>(openvdb::Index(w)) = block.active[w];
        leaf->setValueMask(mask);
        leaves[b] = leaf.release();
      }
    });
    for (Leaf* leaf : leaves) grid->tree().addLeaf(leaf);
    std::vector<BandBlock>().swap(blocks);
  }
  chunks.clear();
  openvdb::tools::signedFloodFillWithValues(grid->tree(), outside, inside);
  return grid;
}

/// @brief The index offset of an analytic grid: its blocks from index 0 up (to a multiple of 16,
/// the windows' side, so that the windows and leaf nodes split the band as without it). A grid
/// across index 0 takes an upper internal node (256 KiB, zeroed) per octant it reaches, and a
/// lower one (32 KiB) per octant at least: bench/run's graded scene (the unit cube and its
/// exterior band) took 8 of each, and the serial insertion of its leaf nodes 3.6 to 8 ms, now
/// 0.1 to 0.2 (5 runs each); the grid's memory 5.3 -> 3.2 MB.
openvdb::Coord indexOffset(const BandChunks& chunks) {
  if (chunks.empty()) return openvdb::Coord(0);
  std::array<int, 3> lo = chunks.front().front().origin;
  for (const std::vector<BandBlock>& blocks : chunks)
    for (const BandBlock& block : blocks)
      for (int i = 0; i < 3; ++i) lo[i] = std::min(lo[i], block.origin[i]);
  openvdb::Coord offset;
  // Far from the origin (Coord is int32) the grid keeps its indices.
  constexpr int kFarthest = 1 << 28;
  for (int i = 0; i < 3; ++i) offset[i] = std::abs(lo[i]) < kFarthest ? -(lo[i] & ~(kIndexOffsetStep - 1)) : 0;
  return offset;
}

// ---------------------------------------------------------------------------------------------
// The local feature size: closest boundary points in a band inside the domain, the medial points
// where they jump, and the distance to those by vector propagation (see voxelize.h).

constexpr int kLatticeMargin = 3;           ///< lattice voxels around the domain's box
constexpr float kExteriorBandVoxels = 2;    ///< no estimate outside: the least band meshToVolume keeps
constexpr double kMedialCos = 0.5;          ///< directions to the closest points > 60 degrees apart
constexpr double kMedialSeparation = 1.5;   ///< closest points > 1.5 voxels apart
constexpr int kPropagationRounds = 2;       ///< rounds of a forward and a backward sweep
constexpr double kVoxelsPerFloor = 2.5;     ///< defaultFeatureSizeVoxelSize: as for `boundary`
constexpr double kVoxelsAcrossThinnest = 10;     ///< the default resolution's aim
constexpr double kLeastVoxelsAcrossThinnest = 4; ///< ... and its limit whatever the floor
constexpr double kFirstPassDivisions = 100; ///< of the domain's largest extent
constexpr double kFirstPassPoints = 2.5e5;  ///< lattice points in the domain's box

constexpr int kSide = FeatureSizeLattice::kBlockSide;
constexpr int kPoints = FeatureSizeLattice::kBlockPoints;

/// What the estimate knows at a lattice point of a stored block.
enum class PointKind : std::uint8_t {
  Outside,  ///< outside the domain: no estimate
  Band,     ///< inside, within the band: closest point known
  Deep      ///< inside, beyond the band: lfs >= d >= reach
};

/// Per stored block: kinds, closest boundary points (as offsets from the point, index units)
/// and the nearest medial point found so far (index, squared distance in index units).
struct BlockWork {
  std::array<PointKind, kPoints> kind;
  std::array<openvdb::Vec3f, kPoints> closest;
  std::array<std::int32_t, kPoints> medial;
  std::array<float, kPoints> medialSq;
};

openvdb::Coord pointCoord(const std::array<int, 3>& origin, int offset) {
  return openvdb::Coord(origin[0] + offset % kSide, origin[1] + (offset / kSide) % kSide,
                        origin[2] + offset / (kSide * kSide));
}

std::array<int, 3> toArray(const openvdb::Coord& c) { return {c[0], c[1], c[2]}; }

/// Squared distance (index units) from v to quad `poly` of the mesh, and the closest point. The
/// quad is split as meshToVolume splits it.
double quadSquaredDistance(const BoundaryMesh& mesh, std::size_t poly, const openvdb::Vec3d& v,
                           openvdb::Vec3d& closest) {
  const openvdb::Vec4I& q = mesh.quads[poly];
  const openvdb::Vec3d& a = mesh.points[q[0]];
  const openvdb::Vec3d& b = mesh.points[q[1]];
  const openvdb::Vec3d& c = mesh.points[q[2]];
  const openvdb::Vec3d& d = mesh.points[q[3]];
  openvdb::Vec3d uvw;
  const openvdb::Vec3d p1 = openvdb::math::closestPointOnTriangleToPoint(a, c, b, v, uvw);
  const openvdb::Vec3d p2 = openvdb::math::closestPointOnTriangleToPoint(a, d, c, v, uvw);
  const double d1 = (v - p1).lengthSqr(), d2 = (v - p2).lengthSqr();
  closest = d2 < d1 ? p2 : p1;
  return std::min(d1, d2);
}

void validate(const FeatureSizeOptions& o) {
  if (!(o.voxelSize > 0) || !std::isfinite(o.voxelSize))
    throw std::invalid_argument("voxel size must be positive and finite, got " + formatLength(o.voxelSize));
  if (!(o.reach > 0) || !std::isfinite(o.reach))
    throw std::invalid_argument("reach must be positive and finite, got " + formatLength(o.reach));
}

/// The 13 lattice offsets that precede a point in raster order (z, then y, then x ascending).
std::vector<std::array<int, 3>> precedingOffsets() {
  std::vector<std::array<int, 3>> r;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (dz < 0 || (dz == 0 && (dy < 0 || (dy == 0 && dx < 0)))) r.push_back({dx, dy, dz});
  return r;
}

/// Vector propagation of the nearest medial point over the stored points (Danielsson's method
/// with the 26-neighbourhood): sweeps in raster order and back, each point taking a neighbour's
/// medial point when that one is nearer. Sequential, hence deterministic.
void propagateNearestMedial(const FeatureSizeLattice& lattice, std::vector<BlockWork>& work,
                            const std::vector<openvdb::Vec3d>& medial) {
  const std::vector<std::array<int, 3>> before = precedingOffsets();
  for (int round = 0; round < 2 * kPropagationRounds; ++round) {
    const bool forward = round % 2 == 0;
    const int sign = forward ? 1 : -1;
    lattice.sweep(forward, [&](std::int32_t b, int offset, const std::array<int, 3>& q,
                               const FeatureSizeLattice::Neighbours& around) {
      BlockWork& w = work[std::size_t(b)];
      std::int32_t& mine = w.medial[std::size_t(offset)];
      float& mineSq = w.medialSq[std::size_t(offset)];
      const openvdb::Vec3d qv(q[0], q[1], q[2]);
      const bool inner = around.inner();
      for (const auto& d : before) {
        int no = offset + sign * ((d[2] * kSide + d[1]) * kSide + d[0]);
        const std::int32_t nb = inner ? b : around(sign * d[0], sign * d[1], sign * d[2], no);
        if (nb < 0) continue;
        const std::int32_t m = work[std::size_t(nb)].medial[std::size_t(no)];
        if (m < 0 || m == mine) continue;
        const float d2 = float((qv - medial[std::size_t(m)]).lengthSqr());
        if (d2 < mineSq || (d2 == mineSq && m < mine)) {
          mineSq = d2;
          mine = m;
        }
      }
    });
  }
}

}  // namespace

// The implementations behind voxelize.h's functions (their names there are voxelize.cpp's).
namespace openvdb_module {

std::shared_ptr<const BoundaryDistance<3>> gridOfPlan(const CsgDomain<3>& domain, const BandPlan& plan,
                                                      BandChunks* blocks, VoxelizeStats* stats) {
  const float voxelSize = plan.voxelSize;
  const float halfWidth = static_cast<float>(plan.bandVoxels);
  const openvdb::math::Transform::Ptr xform =
      openvdb::math::Transform::createLinearTransform(double(voxelSize));

  FloatGrid::Ptr grid;
  openvdb::Coord offset(0);
  if (blocks) {
    offset = indexOffset(*blocks);
    grid = gridOfBlocks(*blocks, offset, -plan.interiorLength(), plan.exteriorLength());
    // Index (i,j,k) + offset is the world point (i,j,k) * voxelSize.
    xform->postTranslate(-offset.asVec3d() * double(voxelSize));
  } else {
    // The analytic grid is made without it: openvdb::initialize registers the types that reading
    // and writing files need (1.2 to 2 ms on bench/run's graded scene, after the loading and
    // before anything else could run); the mesh's tools are kept on the documented side.
    initializeOpenVdb();
    FloatGrid::Ptr combined = nodeLevelSet(domain.root(), voxelSize, std::min(halfWidth, kSignBandVoxels));
    closeZeros(*combined);
    if (combined->activeVoxelCount() > 0)
      grid = rebuildBand(domain, *combined, *xform, halfWidth, plan.exteriorWidth);
  }
  // Nothing resolved by the grid (empty domain): everything reads as reach, outside.
  if (!grid || grid->activeVoxelCount() == 0) grid = openvdb::createLevelSet<FloatGrid>(voxelSize, halfWidth);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  grid->setTransform(xform->copy());
  grid->setName("boundary_distance");

  if (stats) {
    stats->voxelSize = double(voxelSize);
    stats->bandWidth = double(plan.interiorLength());
    stats->exteriorBandWidth = double(plan.exteriorLength());
    stats->bandVoxels = plan.bandVoxels;
    stats->method = plan.method;
    stats->estimatedVoxels = plan.estimatedVoxels;
    stats->activeVoxels = grid->activeVoxelCount();
  }
  // The float product, as the band's values beyond it (see rebuildBand).
  auto distance =
      std::make_shared<VdbBoundaryDistance>(grid, double(voxelSize), double(plan.interiorLength()), offset);
  if (stats) stats->memoryBytes = distance->memoryBytes();
  return distance;
}

std::shared_ptr<const FeatureSizeLattice> estimateFeatureSize(const CsgDomain<3>& domain,
                                                              const FeatureSizeOptions& options,
                                                              FeatureSizeStats* stats) {
  validate(options);
  const AABB<3>& box = domain.bounds();
  // Every grid uses the float voxel size of voxelizeDomain: index i is the world point i * h.
  const float voxel = static_cast<float>(options.voxelSize);
  const double h = double(voxel), reach = options.reach;
  auto noPointInside = [&] {
    return std::invalid_argument("no point of the feature-size lattice (voxel size " + formatLength(h) +
                                 ") lies inside the domain; lower grid.voxel_size");
  };
  if (box.empty()) throw noPointInside();
  for (int k = 0; k < 3; ++k)
    if (!(std::max(std::abs(box.lo[k]), std::abs(box.hi[k])) / h < 1e9))
      throw std::invalid_argument("the domain's box is too many voxels of size " + formatLength(h) + " from the origin");

  auto lattice = std::make_shared<FeatureSizeLattice>();
  lattice->voxelSize = h;
  lattice->reach = reach;
  double boxPoints = 1;
  for (int k = 0; k < 3; ++k) {
    const int lo = int(std::floor(box.lo[k] / h)) - kLatticeMargin;
    const int hi = int(std::ceil(box.hi[k] / h)) + kLatticeMargin;
    auto floorDiv = [](int a) { return a >= 0 ? a / kSide : -((-a + kSide - 1) / kSide); };
    lattice->firstBlock[k] = floorDiv(lo);
    lattice->blockCounts[k] = floorDiv(hi) - lattice->firstBlock[k] + 1;
    boxPoints *= double(lattice->blockCounts[k]) * kSide;
  }
  // A stored block is within reach of the boundary by the CSG distance at its center.
  const double blockHalfDiagonal = 0.5 * std::sqrt(3.0) * (kSide - 1) * h;
  const std::uint64_t estimate = std::min(
      toCount(boxPoints), estimateBandVoxels(domain, h, reach + 2 * blockHalfDiagonal));
  if (estimate > options.maxVoxels) {
    throw LimitError("the feature-size grid would need about " + formatCount(double(estimate)) +
                     " voxels (voxel size " + formatLength(h) + ", reach " + formatLength(reach) +
                     "), more than the limit " + formatCount(double(options.maxVoxels)) +
                     "; raise grid.voxel_size");
  }
  const std::array<int, 3>& counts = lattice->blockCounts;
  lattice->blockIndex.assign(std::size_t(counts[0]) * std::size_t(counts[1]) * std::size_t(counts[2]), -1);
  std::vector<std::array<int, 3>> origins;  // of the stored blocks (lattice coordinates)
  std::size_t n = 0;
  for (int bz = 0; bz < counts[2]; ++bz)
    for (int by = 0; by < counts[1]; ++by)
      for (int bx = 0; bx < counts[0]; ++bx, ++n) {
        const std::array<int, 3> origin{(lattice->firstBlock[0] + bx) * kSide, (lattice->firstBlock[1] + by) * kSide,
                                        (lattice->firstBlock[2] + bz) * kSide};
        const Vec<3> center{{(origin[0] + 0.5 * (kSide - 1)) * h, (origin[1] + 0.5 * (kSide - 1)) * h,
                             (origin[2] + 0.5 * (kSide - 1)) * h}};
        if (std::abs(domain.signedBound(center)) - blockHalfDiagonal >= reach) continue;
        lattice->blockIndex[n] = std::int32_t(origins.size());
        origins.push_back(origin);
      }

  initializeOpenVdb();
  const openvdb::math::Transform::Ptr xform = openvdb::math::Transform::createLinearTransform(h);
  FloatGrid::Ptr sign = nodeLevelSet(domain.root(), voxel, kSignBandVoxels);
  closeZeros(*sign);
  if (sign->activeVoxelCount() == 0) throw noPointInside();
  const BoundaryMesh mesh = contourBoundary(domain, *sign, h);

  // Distances inside to the band's depth, with each voxel's closest polygon. Signed, so that the
  // band can be deep inside and thin outside; its sign (cavities filled in) is not used.
  namespace vt = openvdb::tools;
  vt::QuadAndTriangleDataAdapter<openvdb::Vec3d, openvdb::Vec4I> adapter(mesh.points, mesh.quads);
  openvdb::Int32Grid::Ptr polygons = openvdb::Int32Grid::create(std::int32_t(openvdb::util::INVALID_IDX));
  FloatGrid::Ptr dist = vt::meshToVolume<FloatGrid>(adapter, *xform, kExteriorBandVoxels, float(reach / h) + 2,
                                                    vt::DISABLE_RENORMALIZATION, polygons.get());

  // Kinds and closest points. The closest polygon is re-decided among those meshToVolume recorded
  // at the point and its 6 neighbours (a point on a medial sheet has some on either side), ties
  // to the lowest index: a point equidistant from two polygons gets the same closest point
  // whichever of them meshToVolume kept (its choice among ties is not specified).
  std::vector<BlockWork> work(origins.size());
  std::vector<std::pair<openvdb::Vec3d, double>> quadSpheres(mesh.quads.size());  // to skip far quads
  for (std::size_t q = 0; q < mesh.quads.size(); ++q) {
    openvdb::Vec3d center(0, 0, 0);
    for (int k = 0; k < 4; ++k) center += 0.25 * mesh.points[mesh.quads[q][k]];
    double radius = 0;
    for (int k = 0; k < 4; ++k) radius = std::max(radius, (mesh.points[mesh.quads[q][k]] - center).length());
    quadSpheres[q] = {center, radius};
  }
  const FloatTree& signTree = sign->constTree();
  const FloatTree& distTree = dist->constTree();
  const openvdb::Int32Tree& polygonTree = polygons->constTree();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, origins.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    openvdb::tree::ValueAccessor<const FloatTree, false> signAcc(signTree), distAcc(distTree);
    openvdb::tree::ValueAccessor<const openvdb::Int32Tree, false> polyAcc(polygonTree);
    std::vector<std::int32_t> candidates;
    for (std::size_t b = r.begin(); b != r.end(); ++b) {
      BlockWork& w = work[b];
      w.medial.fill(-1);
      w.medialSq.fill(std::numeric_limits<float>::infinity());
      for (int o = 0; o < kPoints; ++o) {
        const openvdb::Coord c = pointCoord(origins[b], o);
        if (!(signAcc.getValue(c) < 0)) {
          w.kind[std::size_t(o)] = PointKind::Outside;
          continue;
        }
        if (!distAcc.isValueOn(c)) {
          w.kind[std::size_t(o)] = PointKind::Deep;
          continue;
        }
        candidates.clear();
        for (int n = 0; n < 7; ++n) {
          openvdb::Coord nc = c;
          if (n > 0) nc[(n - 1) / 2] += n % 2 ? -1 : 1;
          const std::int32_t p = polyAcc.getValue(nc);
          if ((n == 0 || polyAcc.isValueOn(nc)) && p >= 0 && std::size_t(p) < mesh.quads.size())
            candidates.push_back(p);
        }
        std::sort(candidates.begin(), candidates.end());
        candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
        if (candidates.empty()) {
          w.kind[std::size_t(o)] = PointKind::Deep;
          continue;
        }
        const openvdb::Vec3d v = c.asVec3d();
        double best = std::numeric_limits<double>::infinity();
        std::int32_t bestPolygon = -1;
        openvdb::Vec3d closest(0, 0, 0), cp;
        for (const std::int32_t p : candidates) {  // ascending: a tie keeps the lowest index
          const auto& [center, radius] = quadSpheres[std::size_t(p)];
          const double lower = (v - center).length() - radius;
          if (lower > 0 && lower * lower > best * (1 + 1e-9)) continue;  // farther than the best
          const double d2 = quadSquaredDistance(mesh, std::size_t(p), v, cp);
          if (d2 < best || (d2 == best && p < bestPolygon)) {
            best = d2;
            bestPolygon = p;
            closest = cp;
          }
        }
        w.kind[std::size_t(o)] = PointKind::Band;
        w.closest[std::size_t(o)] = openvdb::Vec3f(closest - v);
      }
    }
  });
  dist.reset();
  polygons.reset();
  sign.reset();

  // Medial points on the lattice edges where the closest-point map jumps; and the local maxima
  // of the distance (26 neighbours), the half-thickness of a wall or a rod, or a ball's radius.
  std::vector<std::vector<openvdb::Vec3d>> found(origins.size());
  std::vector<double> smallestMaximum(origins.size(), std::numeric_limits<double>::infinity());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, origins.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t b = r.begin(); b != r.end(); ++b) {
      const BlockWork& w = work[b];
      for (int o = 0; o < kPoints; ++o) {
        if (w.kind[std::size_t(o)] != PointKind::Band) continue;
        const openvdb::Coord c = pointCoord(origins[b], o);
        const openvdb::Vec3d v = c.asVec3d();
        const openvdb::Vec3d toV = -openvdb::Vec3d(w.closest[std::size_t(o)]);  // c(v) -> v
        const openvdb::Vec3d cv = v - toV;
        const double lenV = toV.length();
        if (!(lenV > 1e-9)) continue;
        bool maximum = true;
        for (int n = 0; n < 27 && maximum; ++n) {
          if (n == 13) continue;  // the point itself
          int no = 0;
          const std::int32_t nb = lattice->locate(toArray(c.offsetBy(n % 3 - 1, n / 3 % 3 - 1, n / 9 - 1)), no);
          if (nb < 0) continue;
          const PointKind kind = work[std::size_t(nb)].kind[std::size_t(no)];
          maximum = kind == PointKind::Outside ||
                    (kind == PointKind::Band &&
                     openvdb::Vec3d(work[std::size_t(nb)].closest[std::size_t(no)]).length() <= lenV);
        }
        if (maximum) smallestMaximum[b] = std::min(smallestMaximum[b], lenV);
        for (int axis = 0; axis < 3; ++axis) {
          openvdb::Coord uc = c;
          uc[axis] += 1;
          int uo = 0;
          const std::int32_t ub = lattice->locate(toArray(uc), uo);
          if (ub < 0 || work[std::size_t(ub)].kind[std::size_t(uo)] != PointKind::Band) continue;
          const openvdb::Vec3d u = uc.asVec3d();
          const openvdb::Vec3d toU = -openvdb::Vec3d(work[std::size_t(ub)].closest[std::size_t(uo)]);
          const openvdb::Vec3d cu = u - toU;
          const double lenU = toU.length();
          if (!(lenU > 1e-9)) continue;
          const double cosine = toV.dot(toU) / (lenV * lenU);
          if (!(cosine < kMedialCos) || !((cv - cu).length() > kMedialSeparation)) continue;
          // The point v + s e of the edge equidistant from c(v) and c(u).
          const double denominator = 2 * (cu[axis] - cv[axis]);
          const double numerator = (v - cu).lengthSqr() - (v - cv).lengthSqr();
          double s = std::abs(denominator) > 1e-12 ? numerator / denominator : 0.5;
          s = std::min(std::max(s, 0.0), 1.0);
          openvdb::Vec3d p = v;
          p[axis] += s;
          found[b].push_back(p);
        }
      }
    }
  });
  std::vector<openvdb::Vec3d> medial;  // index space
  for (auto& part : found) medial.insert(medial.end(), part.begin(), part.end());
  found = {};

  // Distance to the nearest medial point: seeded at the corners of each medial point's cell.
  for (std::size_t m = 0; m < medial.size(); ++m) {
    const openvdb::Vec3d& p = medial[m];
    const int x0 = int(std::floor(p[0])), y0 = int(std::floor(p[1])), z0 = int(std::floor(p[2]));
    for (int corner = 0; corner < 8; ++corner) {
      const std::array<int, 3> q{x0 + (corner & 1), y0 + ((corner >> 1) & 1), z0 + ((corner >> 2) & 1)};
      int o = 0;
      const std::int32_t b = lattice->locate(q, o);
      if (b < 0) continue;
      BlockWork& w = work[std::size_t(b)];
      const float d2 = float((openvdb::Vec3d(q[0], q[1], q[2]) - p).lengthSqr());
      if (d2 < w.medialSq[std::size_t(o)]) {
        w.medialSq[std::size_t(o)] = d2;
        w.medial[std::size_t(o)] = std::int32_t(m);
      }
    }
  }
  propagateNearestMedial(*lattice, work, medial);

  // lfs = min(d + dist(x, M), reach); +inf outside.
  lattice->blocks.resize(origins.size());
  std::uint64_t inside = 0, band = 0;
  for (std::size_t b = 0; b < origins.size(); ++b) {
    const BlockWork& w = work[b];
    FeatureSizeLattice::Block& out = lattice->blocks[b];
    for (int o = 0; o < kPoints; ++o) {
      switch (w.kind[std::size_t(o)]) {
        case PointKind::Outside:
          out[std::size_t(o)] = std::numeric_limits<float>::infinity();
          break;
        case PointKind::Deep:
          ++inside;
          out[std::size_t(o)] = float(reach);
          break;
        case PointKind::Band: {
          ++inside;
          ++band;
          const double d = double(w.closest[std::size_t(o)].length());
          const double lfs = (d + std::sqrt(double(w.medialSq[std::size_t(o)]))) * h;
          out[std::size_t(o)] = float(std::min(lfs, reach));
          break;
        }
      }
    }
  }
  if (inside == 0) throw noPointInside();

  if (stats) {
    stats->voxelSize = h;
    stats->reach = reach;
    stats->estimatedVoxels = estimate;
    stats->storedPoints = std::uint64_t(origins.size()) * kPoints;
    stats->interiorPoints = band;
    stats->medialPoints = medial.size();
    double thinnest = std::numeric_limits<double>::infinity();
    for (const double m : smallestMaximum) thinnest = std::min(thinnest, 2 * m * h);
    stats->thinnestPart = thinnest;
    stats->memoryBytes = lattice->blocks.size() * sizeof(FeatureSizeLattice::Block) +
                         lattice->blockIndex.size() * sizeof(std::int32_t);
  }
  return lattice;
}

double defaultFeatureSizeVoxelSize(const CsgDomain<3>& domain, double floor, double reach,
                                   std::uint64_t maxVoxels) {
  if (!(floor > 0) || !std::isfinite(floor))
    throw std::invalid_argument("the feature size floor must be positive and finite, got " + formatLength(floor));
  if (!(reach >= 0) || !std::isfinite(reach))
    throw std::invalid_argument("reach must be non-negative and finite, got " + formatLength(reach));
  const AABB<3>& box = domain.bounds();
  FeatureSizeOptions first;
  first.voxelSize = std::min(box.maxExtent() / kFirstPassDivisions, std::cbrt(box.volume() / kFirstPassPoints));
  first.reach = reach + 2 * first.voxelSize;
  first.maxVoxels = maxVoxels;
  FeatureSizeStats st;
  openvdb_module::estimateFeatureSize(domain, first, &st);
  const double t = st.thinnestPart;
  return std::min(t / kLeastVoxelsAcrossThinnest,
                  std::max(floor / kVoxelsPerFloor, std::min(t, 2 * reach) / kVoxelsAcrossThinnest));
}

double sampleSignedDistance(const BoundaryDistance<3>& grid, const Vec<3>& x) {
  const auto* g = dynamic_cast<const VdbBoundaryDistance*>(&grid);
  if (!g) throw std::invalid_argument("sampleSignedDistance: not a grid made by voxelizeDomain");
  return g->signedDistance(x);
}

}  // namespace openvdb_module

}  // namespace wellspaced

extern "C" __attribute__((visibility("default"))) const wellspaced::VoxelizeModule* wellspacedVoxelizeModule() {
  namespace m = wellspaced::openvdb_module;
  static const wellspaced::VoxelizeModule table{m::gridOfPlan, m::sampleSignedDistance, m::estimateFeatureSize,
                                                m::defaultFeatureSizeVoxelSize};
  return &table;
}
