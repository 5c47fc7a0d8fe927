/// @file voxelize_module.h
/// @brief The interface between voxelize.cpp and the module that does the work with OpenVDB
///        (voxelize_openvdb.cpp, loaded on first use; see openvdb_module.h).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "wellspaced/csg/voxelize.h"

namespace wellspaced {

/// The grid that voxelizeDomain makes, decided before any work (voxelize.cpp's planBand).
struct BandPlan {
  /// Every grid uses this float voxel size (createLevelSetSphere takes a float), hence one
  /// transform: index (i,j,k) is the world point (i,j,k) * voxelSize, up to the grid's offset.
  float voxelSize = 0;
  int bandVoxels = 0;       ///< the interior band's half-width, voxels
  float exteriorWidth = 0;  ///< the exterior band's, voxels (at most bandVoxels)
  VoxelizeMethod method = VoxelizeMethod::Mesh;
  std::uint64_t estimatedVoxels = 0;  ///< estimateBandVoxels' count, within the limit

  /// The interior band's width in length units (the float product: the grid's reach, and negated
  /// its value beyond the band inside).
  float interiorLength() const { return float(bandVoxels) * voxelSize; }
  /// The exterior band's (its value beyond the band outside).
  float exteriorLength() const { return exteriorWidth * voxelSize; }
};

/// @brief A leaf node's block of the analytic band (VoxelizeMethod::Analytic): the values of its
/// 8^3 voxels (length units, negative inside) and which of them are active, in the leaf node's
/// order (x-major: voxel (i,j,k) from the origin is entry (i * 8 + j) * 8 + k).
struct BandBlock {
  static constexpr int kSide = 8;
  static constexpr int kVoxels = kSide * kSide * kSide;
  std::array<int, 3> origin;  ///< index coordinates of voxel (0,0,0), multiples of kSide
  std::array<float, kVoxels> values;
  std::array<std::uint64_t, kVoxels / 64> active;  ///< bit e of word e / 64: entry e is in the band
};

/// @brief The analytic band's blocks, in chunks of at most kBandChunk: the grid takes them a chunk
/// at a time and frees each, so that the blocks and the grid's leaf nodes (the same size) are
/// not both held whole.
using BandChunks = std::vector<std::vector<BandBlock>>;
inline constexpr std::size_t kBandChunk = 2048;  ///< blocks (4 MiB)

/// The module's implementations of voxelize.h, by name.
struct VoxelizeModule {
  /// The grid of the plan: from `blocks` (the analytic band's, consumed) for the analytic
  /// method, else (blocks null) from the primitives' level sets.
  std::shared_ptr<const BoundaryDistance<3>> (*gridOfPlan)(const CsgDomain<3>&, const BandPlan&, BandChunks* blocks,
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

/// "%g" of a length: 0.001, 0.05, 1e-05.
inline std::string formatLength(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// A large count with two significant digits: 1.2e9, 4e8 (plain integer below 10^4).
inline std::string formatCount(double v) {
  char buf[64];
  if (!std::isfinite(v)) return "inf";
  if (v < 1e4) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  std::snprintf(buf, sizeof buf, "%.1e", v);  // "1.2e+09"
  std::string s(buf);
  const auto e = s.find('e');
  std::string mantissa = s.substr(0, e);
  if (mantissa.size() >= 2 && mantissa.compare(mantissa.size() - 2, 2, ".0") == 0)
    mantissa.resize(mantissa.size() - 2);
  const int exponent = std::atoi(s.c_str() + e + 1);
  return mantissa + "e" + std::to_string(exponent);
}

inline constexpr const char* kVoxelizeModuleFile = "libwellspaced_csg_openvdb.so";
inline constexpr const char* kVoxelizeModuleSymbol = "wellspacedVoxelizeModule";

}  // namespace wellspaced

/// The module's table (extern "C": found by name with dlsym).
extern "C" const wellspaced::VoxelizeModule* wellspacedVoxelizeModule();
