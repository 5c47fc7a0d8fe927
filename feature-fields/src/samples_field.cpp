/// @file samples_field.cpp
/// @brief The `samples` node: spacing values at scattered points, extended by the exact lower
///        Lipschitz envelope.
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "cone_envelope.h"
#include "node_support.h"
#include "wellspaced/fields/data_fields.h"

namespace wellspaced {

namespace {


using detail::kSlack;
using detail::num;

template <int D>
class SamplesNode final : public detail::LeafNode<D> {
 public:
  SamplesNode(SpacingSamples<D> samples, double grading, std::string source)
      : count_(samples.points.size()),
        envelope_(std::move(samples.points), std::move(samples.spacing), grading),
        source_(std::move(source)) {}

  double value(const Vec<D>& x) const override { return envelope_.value(x); }
  /// lo: the exact minimum over the box; hi: the value at the center plus grading times the
  /// half diagonal (the envelope is grading-Lipschitz).
  Interval bounds(const AABB<D>& box) const override {
    const double hi = envelope_.value(box.center()) + envelope_.slope() * box.halfDiagonal();
    return {envelope_.minimum(box) * (1 - kSlack), hi * (1 + kSlack)};
  }
  /// A minimum of grading-Lipschitz cones is grading-Lipschitz.
  double lipschitz(const AABB<D>&) const override { return envelope_.slope(); }
  std::string describe() const override {
    return "samples(" + source_ + ", " + std::to_string(count_) + " samples, grading " + num(envelope_.slope()) +
           ")";
  }

 private:
  std::size_t count_;
  detail::ConeEnvelope<D> envelope_;
  std::string source_;
};

}  // namespace

template <int D>
FieldPtr<D> makeSamplesField(SpacingSamples<D> samples, double grading, const std::string& source) {
  if (samples.points.empty() || samples.points.size() != samples.spacing.size())
    throw std::invalid_argument("samples need at least one point and one spacing per point");
  if (!(grading >= 0) || !std::isfinite(grading))
    throw std::invalid_argument("grading must be non-negative and finite, got " + num(grading));
  for (std::size_t i = 0; i < samples.points.size(); ++i) {
    for (int k = 0; k < D; ++k)
      if (!std::isfinite(samples.points[i][k])) throw std::invalid_argument("sample points must be finite");
    if (!(samples.spacing[i] > 0) || !std::isfinite(samples.spacing[i]))
      throw std::invalid_argument("sample spacing must be positive and finite, got " + num(samples.spacing[i]));
  }
  return std::make_unique<SamplesNode<D>>(std::move(samples), grading, source);
}

template FieldPtr<2> makeSamplesField<2>(SpacingSamples<2>, double, const std::string&);
template FieldPtr<3> makeSamplesField<3>(SpacingSamples<3>, double, const std::string&);

}  // namespace wellspaced
