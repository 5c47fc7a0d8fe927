/// @file boundary_distance.h
/// @brief The distance to the domain's boundary as the spacing formula sees it (the `boundary`
///        feature), independent of how it is computed (an OpenVDB grid in 3D).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "wellspaced/csg/vec.h"

namespace wellspaced {

template <int D>
class BoundaryDistance {
 public:
  virtual ~BoundaryDistance() = default;
  /// Unsigned distance from x to the boundary, clamped to reach(): exact up to the grid's
  /// discretization error where the true distance is below reach(), reach() beyond. Outside the
  /// domain a grid may clamp at a smaller distance (VoxelizeOptions::exteriorBandWidth): never
  /// more than the true distance, so bounds over boxes stay sound.
  /// Thread-safe.
  virtual double distance(const Vec<D>& x) const = 0;
  /// distance() at n points, to the bit: out[i] = distance(x[i]). The default calls distance().
  virtual void distances(const Vec<D>* x, std::size_t n, double* out) const {
    for (std::size_t i = 0; i < n; ++i) out[i] = distance(x[i]);
  }
  /// Band half-width in length units: distances at or beyond it read as reach().
  virtual double reach() const = 0;
  /// @brief Sound bounds lo <= distance(x) <= hi over the closed box, up to the rounding of
  /// double arithmetic (callers add their slack). The default uses sqrt(D) as the Lipschitz
  /// constant around the centre's distance: the multilinear interpolant of samples of a
  /// 1-Lipschitz function has each partial derivative bounded by 1, hence a gradient of norm at
  /// most sqrt(D). A grid can do better from its samples (see voxelize_openvdb.cpp).
  /// @param[out] lo, hi length units, 0 <= lo <= hi <= reach()
  virtual void bounds(const AABB<D>& box, double& lo, double& hi) const {
    const double centre = distance(box.center());
    const double spread = std::sqrt(double(D)) * box.halfDiagonal();
    lo = centre > spread ? centre - spread : 0;
    hi = std::min(reach(), centre + spread);
  }
};

}  // namespace wellspaced
