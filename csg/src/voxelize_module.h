/// @file voxelize_module.h
/// @brief The interface between voxelize.cpp and the module that does the work with OpenVDB
///        (voxelize_openvdb.cpp, loaded on first use; see openvdb_module.h).
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include "wellspaced/csg/voxelize.h"

namespace wellspaced {

/// The module's implementations of voxelize.h, by name.
struct VoxelizeModule {
  std::shared_ptr<const BoundaryDistance<3>> (*voxelizeDomain)(const CsgDomain<3>&, const VoxelizeOptions&,
                                                              VoxelizeStats*);
  double (*sampleSignedDistance)(const BoundaryDistance<3>&, const Vec<3>&);
  std::shared_ptr<const FeatureSizeLattice> (*estimateFeatureSize)(const CsgDomain<3>&, const FeatureSizeOptions&,
                                                                  FeatureSizeStats*);
  double (*defaultFeatureSizeVoxelSize)(const CsgDomain<3>&, double, double, std::uint64_t);
};

/// Saturating double -> uint64 conversion (rounded to nearest) for the estimates.
inline std::uint64_t toCount(double v) {
  if (!(v > 0)) return 0;
  if (v >= 9e18) return std::numeric_limits<std::uint64_t>::max();
  return static_cast<std::uint64_t>(std::llround(v));
}

inline constexpr const char* kVoxelizeModuleFile = "libwellspaced_csg_openvdb.so";
inline constexpr const char* kVoxelizeModuleSymbol = "wellspacedVoxelizeModule";

}  // namespace wellspaced

/// The module's table (extern "C": found by name with dlsym).
extern "C" const wellspaced::VoxelizeModule* wellspacedVoxelizeModule();
