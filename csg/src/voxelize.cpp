/// @file voxelize.cpp
/// @brief voxelize.h's functions: the estimate here, the work in the OpenVDB module
///        (voxelize_openvdb.cpp), loaded on the first call that needs it.
#include "wellspaced/csg/voxelize.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <stdexcept>

#include "voxelize_module.h"
#include "wellspaced/csg/openvdb_module.h"
#include "wellspaced/errors.h"

namespace wellspaced {

namespace {

/// The module's table once loaded (null before): voxelizeDomain overlaps the first load with
/// the band's values.
std::atomic<const VoxelizeModule*> loadedModule{nullptr};

const VoxelizeModule& openVdb() {
  const VoxelizeModule& module = openVdbModuleTable<VoxelizeModule>(
      reinterpret_cast<const void*>(&estimateBandVoxels), kVoxelizeModuleFile, kVoxelizeModuleSymbol);
  loadedModule.store(&module, std::memory_order_release);
  return module;
}

void validate(const VoxelizeOptions& o) {
  if (!(o.voxelSize > 0))
    throw std::invalid_argument("voxel size must be positive, got " + formatLength(o.voxelSize));
  if (!std::isfinite(o.voxelSize))
    throw std::invalid_argument("voxel size must be finite, got " + formatLength(o.voxelSize));
  if (!(o.bandWidth > 0))
    throw std::invalid_argument("band width must be positive, got " + formatLength(o.bandWidth));
  if (!std::isfinite(o.bandWidth))
    throw std::invalid_argument("band width must be finite, got " + formatLength(o.bandWidth));
  if (!(o.exteriorBandWidth >= 0) || !std::isfinite(o.exteriorBandWidth))
    throw std::invalid_argument("exterior band width must be finite and >= 0, got " +
                                formatLength(o.exteriorBandWidth));
}

/// The options checked and turned into voxels, the estimate within the limit.
/// @throw std::invalid_argument, LimitError as voxelizeDomain
BandPlan planBand(const CsgDomain<3>& domain, const VoxelizeOptions& options) {
  validate(options);
  BandPlan plan;
  plan.estimatedVoxels =
      estimateBandVoxels(domain, options.voxelSize, options.bandWidth, options.exteriorBandWidth);
  if (plan.estimatedVoxels > options.maxVoxels) {
    throw LimitError("the distance grid would need about " + formatCount(double(plan.estimatedVoxels)) +
                     " voxels (voxel size " + formatLength(options.voxelSize) + ", band " +
                     formatLength(options.bandWidth) + "), more than the limit " +
                     formatCount(double(options.maxVoxels)) + "; raise grid.voxel_size");
  }
  plan.voxelSize = static_cast<float>(options.voxelSize);
  // A width in voxels, and the voxels of its band: one more than it covers. Tolerance: 0.1 / 0.02
  // must give 5, not 6, despite rounding.
  auto ratio = [&](double width) { return width / options.voxelSize * (1 - 1e-9); };
  auto voxelsFor = [&](double width) { return std::ceil(ratio(width)) + 1; };
  if (!(ratio(options.bandWidth) < 1e6))
    throw std::invalid_argument("band width " + formatLength(options.bandWidth) +
                                " is too many voxels of size " + formatLength(options.voxelSize));
  plan.bandVoxels = static_cast<int>(voxelsFor(options.bandWidth));
  const float halfWidth = static_cast<float>(plan.bandVoxels);
  plan.exteriorWidth = options.exteriorBandWidth > 0
                           ? std::min(halfWidth, static_cast<float>(voxelsFor(options.exteriorBandWidth)))
                           : halfWidth;
  plan.method = domain.exactInside() && options.exteriorBandWidth > 0 ? VoxelizeMethod::Analytic
                                                                      : VoxelizeMethod::Mesh;
  return plan;
}

/// @brief The block of the analytic band from origin (index coordinates): signedBound at its
/// voxels, a row along z at a time (signedBounds; measured on bench/run's graded scene with sizes
/// halved, 5 interleaved runs: the grid phase 0.114 -> 0.090 s, one point at a time against a
/// row). Closed domain: an exact zero is inside (as the mesh method's closeZeros makes it).
/// Inactive voxels hold the band's value beyond it on their side.
void fillBandBlock(const CsgDomain<3>& domain, const BandPlan& plan, const std::array<int, 3>& origin,
                   BandBlock& block) {
  constexpr int kSide = BandBlock::kSide;
  static_assert(CsgDomain<3>::kBatch == kSide, "a batch is a row of a block");
  const double h = double(plan.voxelSize);
  const float inside = -plan.interiorLength(), outside = plan.exteriorLength();
  block.origin = origin;
  block.active.fill(0);
  CsgDomain<3>::Batch x;
  std::array<double, kSide> f;
  for (int i = 0; i < kSide; ++i)
    for (int j = 0; j < kSide; ++j) {
      for (int k = 0; k < kSide; ++k)
        x[std::size_t(k)] = Vec<3>{{(origin[0] + i) * h, (origin[1] + j) * h, (origin[2] + k) * h}};
      domain.signedBounds(x, f);
      for (int k = 0; k < kSide; ++k) {
        const int entry = (i * kSide + j) * kSide + k;
        const float v = float(f[std::size_t(k)]);
        const bool active = v > inside && v < outside;
        block.values[std::size_t(entry)] =
            active ? (v == 0 ? -std::numeric_limits<float>::min() : v) : (v <= 0 ? inside : outside);
        block.active[std::size_t(entry / 64)] |= std::uint64_t{active} << (entry % 64);
      }
    }
}

/// @brief The analytic band's blocks (VoxelizeMethod::Analytic), for the expressions whose
/// signedBound is the exact distance inside (CsgDomain::exactInside: a box minus spheres,
/// intersections): inside, exact distances (a sphere's too, where a mesh has chords); outside, in
/// the thin band that only the trilinear stencils of points inside read, signedBound, a lower
/// bound of the distance that is exact at faces and convex parts. signedBound at the voxels of the
/// 8^3 blocks that can hold a band voxel, found by bisecting the domain's box (signedBound is
/// 1-Lipschitz, so a cube whose center's value is farther from the band than its half-diagonal
/// holds none), in a fixed order (fillBandBlock), the blocks without a band voxel dropped. Needs
/// no OpenVDB: computed while its module loads.
/// @param parallel whether to spread the blocks over TBB's threads (not while the module loads on
///        another thread: see voxelizeDomain)
BandChunks analyticBandBlocks(const CsgDomain<3>& domain, const BandPlan& plan, bool parallel) {
  constexpr int kSide = BandBlock::kSide;
  const double h = double(plan.voxelSize);
  const float inside = -plan.interiorLength(), outside = plan.exteriorLength();
  const AABB<3> box = domain.bounds().expanded(double(outside));
  std::vector<std::array<int, 3>> origins;
  if (!box.empty()) {
    std::array<int, 3> lo;
    int side = kSide;  // voxels, a power of two times the block's
    for (int i = 0; i < 3; ++i) {
      lo[i] = int(std::floor(box.lo[i] / h)) & ~(kSide - 1);
      while (lo[i] + side <= int(std::ceil(box.hi[i] / h))) side *= 2;
    }
    auto visit = [&](auto&& self, const std::array<int, 3>& origin, int n) -> void {
      const double halfSpan = 0.5 * (n - 1) * h;  // voxel centers span (n - 1) voxels
      const Vec<3> c{{origin[0] * h + halfSpan, origin[1] * h + halfSpan, origin[2] * h + halfSpan}};
      const double f = domain.signedBound(c), r = std::sqrt(3.0) * halfSpan;
      if (f - r >= double(outside) || f + r <= double(inside)) return;
      if (n == kSide) {
        origins.push_back(origin);
        return;
      }
      const int m = n / 2;
      for (int k = 0; k < 8; ++k)
        self(self, {origin[0] + (k & 1 ? m : 0), origin[1] + (k & 2 ? m : 0), origin[2] + (k & 4 ? m : 0)}, m);
    };
    visit(visit, lo, side);
  }

  BandChunks chunks;
  for (std::size_t start = 0; start < origins.size(); start += kBandChunk) {
    std::vector<BandBlock> blocks(std::min(kBandChunk, origins.size() - start));
    const auto fill = [&](std::size_t first, std::size_t last) {
      for (std::size_t b = first; b != last; ++b) fillBandBlock(domain, plan, origins[start + b], blocks[b]);
    };
    if (parallel)
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks.size()),
                        [&](const auto& r) { fill(r.begin(), r.end()); });
    else
      fill(0, blocks.size());
    const auto noBandVoxel = [](const BandBlock& block) {
      return std::all_of(block.active.begin(), block.active.end(), [](std::uint64_t word) { return word == 0; });
    };
    blocks.erase(std::remove_if(blocks.begin(), blocks.end(), noBandVoxel), blocks.end());
    if (!blocks.empty()) chunks.push_back(std::move(blocks));
  }
  return chunks;
}

}  // namespace

std::uint64_t estimateBandVoxels(const CsgDomain<3>& domain, double voxelSize, double bandWidth,
                                 double exteriorBandWidth) {
  const double outside = exteriorBandWidth > 0 ? std::min(exteriorBandWidth, bandWidth) : bandWidth;
  const double voxel3 = voxelSize * voxelSize * voxelSize;
  const double band = domain.boundaryMeasureBound() * (bandWidth + outside) / voxel3;
  const AABB<3>& b = domain.bounds();
  if (b.empty()) return 0;
  const AABB<3> e = b.expanded(outside);
  double cap = 1;
  for (int i = 0; i < 3; ++i) cap *= std::ceil((e.hi[i] - e.lo[i]) / voxelSize) + 1;
  return toCount(std::min(band, cap));
}

std::shared_ptr<const BoundaryDistance<3>> voxelizeDomain(const CsgDomain<3>& domain, const VoxelizeOptions& options,
                                                         VoxelizeStats* stats, const std::function<void()>& alongside) {
  const BandPlan plan = planBand(domain, options);
  const bool analytic = plan.method == VoxelizeMethod::Analytic;
  const VoxelizeModule* module = loadedModule.load(std::memory_order_acquire);
  // The first load binds OpenVDB's symbols on one core (about 40 ms here). Meanwhile this thread
  // computes the analytic band's values, without TBB's threads, then does the work alongside,
  // which shares the cores with the loader. TBB's first use opens libraries of its own with
  // dlopen, which would wait for the loader's lock until the load ends: it comes first when the
  // work alongside may use TBB. bench/run's graded scene, 8 interleaved runs: voxelizeDomain
  // 61 -> 54 ms (the band, 6 to 12 ms, ends before the load), the seeds the same bytes; with the
  // boundary pass alongside, 9 interleaved runs: the process 293 -> 273 ms.
  std::future<const VoxelizeModule*> loading;
  if (!module) {
    if (alongside) tbb::parallel_for(0, 2, [](int) {});
    loading = std::async(std::launch::async, [] { return &openVdb(); });
  }
  BandChunks blocks;
  if (analytic) blocks = analyticBandBlocks(domain, plan, module != nullptr);
  if (alongside) alongside();
  if (!module) module = loading.get();
  return module->gridOfPlan(domain, plan, analytic ? &blocks : nullptr, stats);
}

double sampleSignedDistance(const BoundaryDistance<3>& grid, const Vec<3>& x) {
  return openVdb().sampleSignedDistance(grid, x);
}

std::shared_ptr<const FeatureSizeLattice> estimateFeatureSize(const CsgDomain<3>& domain,
                                                              const FeatureSizeOptions& options,
                                                              FeatureSizeStats* stats) {
  return openVdb().estimateFeatureSize(domain, options, stats);
}

double defaultFeatureSizeVoxelSize(const CsgDomain<3>& domain, double floor, double reach, std::uint64_t maxVoxels) {
  return openVdb().defaultFeatureSizeVoxelSize(domain, floor, reach, maxVoxels);
}

}  // namespace wellspaced
