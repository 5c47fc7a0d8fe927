/// @file voxelize_module.h
/// @brief The interface between voxelize.cpp and the module that does the work with OpenVDB
///        (voxelize_openvdb.cpp, loaded on first use; see openvdb_module.h).
#pragma once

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

inline constexpr const char* kVoxelizeModuleFile = "libwellspaced_csg_openvdb.so";
inline constexpr const char* kVoxelizeModuleSymbol = "wellspacedVoxelizeModule";

}  // namespace wellspaced

/// The module's table (extern "C": found by name with dlsym).
extern "C" const wellspaced::VoxelizeModule* wellspacedVoxelizeModule();
