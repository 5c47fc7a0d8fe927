/// @file boundary_distance.h
/// @brief The distance to the domain's boundary as the spacing formula sees it (the `boundary`
///        feature), independent of how it is computed (an OpenVDB grid in 3D).
#pragma once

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
  /// Band half-width in length units: distances at or beyond it read as reach().
  virtual double reach() const = 0;
  /// Sound lower bound of distance() over the closed box. The default uses sqrt(D) as the
  /// Lipschitz constant: the multilinear interpolant of samples of a 1-Lipschitz function has
  /// each partial derivative bounded by 1, hence a gradient of norm at most sqrt(D).
  virtual double lowerBound(const AABB<D>& box) const {
    const double d = distance(box.center()) - std::sqrt(double(D)) * box.halfDiagonal();
    return d > 0 ? d : 0;
  }
};

}  // namespace wellspaced
