/// @file voxelize.cpp
/// @brief voxelize.h's functions: the estimate here, the work in the OpenVDB module
///        (voxelize_openvdb.cpp), loaded on the first call that needs it.
#include "wellspaced/csg/voxelize.h"

#include <algorithm>
#include <cmath>

#include "voxelize_module.h"
#include "wellspaced/csg/openvdb_module.h"

namespace wellspaced {

namespace {

const VoxelizeModule& openVdb() {
  return openVdbModuleTable<VoxelizeModule>(reinterpret_cast<const void*>(&estimateBandVoxels), kVoxelizeModuleFile,
                                            kVoxelizeModuleSymbol);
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
                                                         VoxelizeStats* stats) {
  return openVdb().voxelizeDomain(domain, options, stats);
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
