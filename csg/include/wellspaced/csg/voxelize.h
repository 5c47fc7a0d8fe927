/// @file voxelize.h
/// @brief Voxelize a 3D CSG domain into an OpenVDB signed-distance level set (FloatGrid) whose
///        narrow band holds the true Euclidean distance, and expose it as a BoundaryDistance.
///
/// OpenVDB types stay inside voxelize.cpp: this header is light.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "wellspaced/csg/boundary_distance.h"
#include "wellspaced/csg/csg_tree.h"

namespace wellspaced {

struct VoxelizeOptions {
  double voxelSize = 0.01;        ///< grid resolution (length units), > 0
  double bandWidth = 0.03;        ///< half-width of the narrow band (length units) on each side
  std::uint64_t maxVoxels = 400'000'000;  ///< refuse (LimitError) if the estimate exceeds this
};

struct VoxelizeStats {
  double voxelSize = 0;           ///< resolution actually used
  double bandWidth = 0;           ///< band half-width actually used (length units)
  int bandVoxels = 0;             ///< band half-width in voxels
  std::uint64_t estimatedVoxels = 0;  ///< estimate made before the work
  std::uint64_t activeVoxels = 0; ///< active voxels of the final grid
  std::uint64_t memoryBytes = 0;  ///< grid memory
};

/// Estimated number of active voxels of the narrow band (an upper bound: boundary measure of the
/// primitives times the band's thickness, capped by the expanded bounding box's voxel count).
std::uint64_t estimateBandVoxels(const CsgDomain<3>& domain, double voxelSize, double bandWidth);

/// @brief Build the signed-distance grid of the domain.
/// Primitives are rasterized as level sets, combined with OpenVDB's CSG operations, and the
/// result is rebuilt so that the whole band holds true Euclidean distances to the zero crossing.
/// @param domain the CSG domain
/// @param options resolution and band; see VoxelizeOptions
/// @param[out] stats optional statistics
/// @throw LimitError if the estimated voxel count exceeds options.maxVoxels
/// @throw std::invalid_argument if voxelSize or bandWidth is not positive
std::shared_ptr<const BoundaryDistance<3>> voxelizeDomain(const CsgDomain<3>& domain,
                                                         const VoxelizeOptions& options,
                                                         VoxelizeStats* stats = nullptr);

/// Signed distance read from the grid (negative inside), trilinearly interpolated; for tests.
double sampleSignedDistance(const BoundaryDistance<3>& grid, const Vec<3>& x);

}  // namespace wellspaced
