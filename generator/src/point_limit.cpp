#include "wellspaced/generator/point_limit.h"

#include <array>
#include <cmath>

#include "format_count.h"
#include "wellspaced/errors.h"

namespace wellspaced {

template <int D>
double estimatePointsLowerBound(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale) {
  const AABB<D> bounds = domain.bounds();
  const double side = bounds.maxExtent();
  constexpr int kCells = D == 3 ? 16 : 64;
  const double cell = side / kCells;
  const double ballFactor = D == 3 ? 4.0 / 3.0 * M_PI : M_PI;
  double total = 0;
  std::array<int, D> c{};
  while (true) {
    AABB<D> box;
    for (int i = 0; i < D; ++i) {
      box.lo[i] = bounds.lo[i] + cell * c[i];
      box.hi[i] = box.lo[i] + cell;
    }
    if (domain.classify(box) == BoxClass::Inside)
      total += box.volume() / (ballFactor * std::pow(2.5 * scale * field.bounds(box).hi, D));
    int i = 0;
    for (; i < D && ++c[i] == kCells; ++i) c[i] = 0;
    if (i == D) break;
  }
  return total;
}

template <int D>
void refuseAbovePointLimit(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                           std::uint64_t maxPoints) {
  const double atLeast = estimatePointsLowerBound(domain, field, scale);
  if (atLeast > double(maxPoints))
    throw LimitError("the spacing needs at least about " + formatCount(atLeast) + " points, more than the limit " +
                     formatCount(double(maxPoints)) + "; coarsen the spacing or raise the point limit");
}

template double estimatePointsLowerBound<2>(const CsgDomain<2>&, const SpacingField<2>&, double);
template double estimatePointsLowerBound<3>(const CsgDomain<3>&, const SpacingField<3>&, double);
template void refuseAbovePointLimit<2>(const CsgDomain<2>&, const SpacingField<2>&, double, std::uint64_t);
template void refuseAbovePointLimit<3>(const CsgDomain<3>&, const SpacingField<3>&, double, std::uint64_t);

}  // namespace wellspaced
