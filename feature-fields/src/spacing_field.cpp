/// @file spacing_field.cpp
/// @brief The CFG nodes: basic features max(size, grading * dist(x, Gamma)), boundary, plummer,
///        constant, min and scale, each with sound box bounds and local Lipschitz constants.
///
/// Design notes.
/// - Every basic feature is one final class template Feature<D, G> over a small geometry G whose
///   dist() is inlined into the single virtual value(): no allocation, no further virtual call.
/// - Distance bounds over a box are exact where that is cheap (point, sphere surface, solid box)
///   and otherwise use that the distance to a convex set is a convex function: its maximum over a
///   box is attained at a corner (exact upper bound), and its minimum is at least
///   max(dist(center) - halfDiagonal, gap between the box and the set's bounding box).
/// - Distance bounds are widened by a rounding slack of 1e-12 times the coordinate magnitude so
///   that lo <= value(x) <= hi also holds in floating point. max(size, grading * .), min and
///   multiplication by a positive constant are monotone, and so is their IEEE rounding, so no
///   further slack is needed above the distances.
#include "wellspaced/fields/spacing_field.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "node_support.h"

namespace wellspaced {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// (4 pi / 3)^(1/3).
constexpr double kPlummerK0 = 1.6119919540164696;

// ---------------------------------------------------------------------------------------------
// Formatting and validation.

using detail::kSlack;
using detail::num;
using detail::vec;

template <int D, size_t N>
std::string vecs(const std::array<Vec<D>, N>& vs) {
  std::string s = "[";
  for (size_t i = 0; i < N; ++i) s += (i ? ", " : "") + vec(vs[i]);
  return s + "]";
}

void requirePositive(const char* what, double v) {
  if (!(v > 0) || !std::isfinite(v))
    throw std::invalid_argument(std::string(what) + " must be positive and finite, got " + num(v));
}

void requireNonNegative(const char* what, double v) {
  if (!(v >= 0) || !std::isfinite(v))
    throw std::invalid_argument(std::string(what) + " must be non-negative and finite, got " +
                                num(v));
}

template <int D>
void requireFinite(const char* what, const Vec<D>& v) {
  for (int i = 0; i < D; ++i)
    if (!std::isfinite(v[i]))
      throw std::invalid_argument(std::string(what) + " must have finite coordinates, got " +
                                  vec(v));
}

template <int D>
double maxAbs(const Vec<D>& v) {
  double m = 0;
  for (int i = 0; i < D; ++i) m = std::max(m, std::abs(v[i]));
  return m;
}

template <int D>
double maxAbs(const AABB<D>& b) {
  return std::max(maxAbs(b.lo), maxAbs(b.hi));
}

template <int D>
Vec<D> corner(const AABB<D>& b, int mask) {
  Vec<D> c;
  for (int i = 0; i < D; ++i) c[i] = (mask >> i) & 1 ? b.hi[i] : b.lo[i];
  return c;
}

// ---------------------------------------------------------------------------------------------
// Distance kernels.

/// Squared distance from x to the segment a + t*ab, t in [0, 1]; invLen2 = 1/|ab|^2, or 0 for a
/// degenerate segment (then the distance to a).
template <int D>
inline double segmentSqDist(const Vec<D>& x, const Vec<D>& a, const Vec<D>& ab, double invLen2) {
  const Vec<D> ap = x - a;
  double t = dot(ap, ab) * invLen2;
  t = std::min(std::max(t, 0.0), 1.0);  // branch-free clamp
  return squaredNorm(ap - t * ab);
}

template <int D>
double inverseSquaredLength(const Vec<D>& v) {
  const double l2 = squaredNorm(v);
  return l2 >= DBL_MIN ? 1.0 / l2 : 0.0;
}

Vec<3> cross(const Vec<3>& a, const Vec<3>& b) {
  Vec<3> r;
  r[0] = a[1] * b[2] - a[2] * b[1];
  r[1] = a[2] * b[0] - a[0] * b[2];
  r[2] = a[0] * b[1] - a[1] * b[0];
  return r;
}

/// A triangle in 3D as a surface patch. The closest point is the projection onto the plane when
/// that falls inside the triangle (Ericson's face region, Real-Time Collision Detection 5.1.5),
/// else a point of one of the three edges (his vertex and edge regions). Branch-light form:
/// barycentric coordinates of the projection from a precomputed dual basis, then either the
/// distance to the plane or the smallest clamped edge distance. Robustness: a (numerically)
/// degenerate triangle is the union of its edges; misclassification by rounding near an edge is
/// harmless because the plane and edge distances agree there.
struct Triangle3 {
  Vec<3> a, b, c, ab, ac, bc, unitNormal, dualB, dualC;
  double invAB = 0, invAC = 0, invBC = 0;
  bool degenerate = true;

  Triangle3() = default;
  Triangle3(const Vec<3>& a_, const Vec<3>& b_, const Vec<3>& c_) : a(a_), b(b_), c(c_) {
    ab = b - a;
    ac = c - a;
    bc = c - b;
    invAB = inverseSquaredLength(ab);
    invAC = inverseSquaredLength(ac);
    invBC = inverseSquaredLength(bc);
    const Vec<3> n = cross(ab, ac);
    const double n2 = squaredNorm(n);
    // sin^2 of the angle at a below ~(64 eps)^2: treat as a segment (or a point).
    const double tol = 64 * DBL_EPSILON;
    degenerate = !(n2 > tol * tol * squaredNorm(ab) * squaredNorm(ac)) || !(n2 >= DBL_MIN);
    if (!degenerate) {
      unitNormal = (1.0 / std::sqrt(n2)) * n;
      // dot(ab, dualB) = 1, dot(ac, dualB) = 0; dot(ab, dualC) = 0, dot(ac, dualC) = 1.
      dualB = (1.0 / n2) * cross(ac, n);
      dualC = (1.0 / n2) * cross(n, ab);
    }
  }

  double edgesSqDist(const Vec<3>& p) const {
    return std::min({segmentSqDist(p, a, ab, invAB), segmentSqDist(p, a, ac, invAC),
                     segmentSqDist(p, b, bc, invBC)});
  }

  double sqDist(const Vec<3>& p) const {
    if (!degenerate) {
      const Vec<3> ap = p - a;
      const double s = dot(ap, dualB), t = dot(ap, dualC);
      if (s >= 0 && t >= 0 && s + t <= 1) {  // face region: distance to the plane
        const double h = dot(ap, unitNormal);
        return h * h;
      }
    }
    return edgesSqDist(p);
  }
};

// ---------------------------------------------------------------------------------------------
// Geometries of the basic features. Each has dist(x), bounds(box, lo, hi) (before slack),
// magnitude (largest absolute coordinate, for the slack) and describe().

template <int D>
struct PointGeom {
  Vec<D> p;
  double magnitude = 0;
  double dist(const Vec<D>& x) const { return norm(x - p); }
  void bounds(const AABB<D>& box, double& lo, double& hi) const {
    lo = box.distanceTo(p);
    hi = box.farthestDistanceTo(p);
  }
  std::string describe() const { return "point(at " + vec(p); }
};

/// Bounds of the distance to a convex set (see the file comment).
template <int D, class G>
void convexBounds(const G& g, const AABB<D>& box, const AABB<D>& setBox, double& lo,
                  double& hi) {
  hi = 0;
  for (int m = 0; m < (1 << D); ++m) hi = std::max(hi, g.dist(corner(box, m)));
  lo = std::max({0.0, g.dist(box.center()) - box.halfDiagonal(), box.distanceTo(setBox)});
}

template <int D>
struct SegmentGeom {
  Vec<D> a, b, ab;
  double invLen2 = 0, magnitude = 0;
  AABB<D> aabb;
  double dist(const Vec<D>& x) const { return std::sqrt(segmentSqDist(x, a, ab, invLen2)); }
  void bounds(const AABB<D>& box, double& lo, double& hi) const {
    convexBounds(*this, box, aabb, lo, hi);
  }
  std::string describe() const { return "segment(from " + vec(a) + ", to " + vec(b); }
};

template <int D>
struct SphereGeom {
  Vec<D> center;
  double radius = 0, magnitude = 0;
  double dist(const Vec<D>& x) const { return std::abs(norm(x - center) - radius); }
  void bounds(const AABB<D>& box, double& lo, double& hi) const {
    // r = |x - c| takes exactly the values [rmin, rmax] on the (connected) box.
    const double rmin = box.distanceTo(center), rmax = box.farthestDistanceTo(center);
    const double e0 = std::abs(rmin - radius), e1 = std::abs(rmax - radius);
    lo = (rmin <= radius && radius <= rmax) ? 0.0 : std::min(e0, e1);
    hi = std::max(e0, e1);
  }
  std::string describe() const {
    return "sphere(center " + vec(center) + ", radius " + num(radius);
  }
};

template <int D>
struct BoxGeom {
  AABB<D> b;
  double magnitude = 0;
  double dist(const Vec<D>& x) const { return b.distanceTo(x); }
  void bounds(const AABB<D>& box, double& lo, double& hi) const {
    // Exact: the squared distance is a sum of per-axis convex terms d_i(x_i)^2.
    lo = box.distanceTo(b);
    double s = 0;
    for (int i = 0; i < D; ++i) {
      const double d0 = std::max({b.lo[i] - box.lo[i], 0.0, box.lo[i] - b.hi[i]});
      const double d1 = std::max({b.lo[i] - box.hi[i], 0.0, box.hi[i] - b.hi[i]});
      const double d = std::max(d0, d1);
      s += d * d;
    }
    hi = std::sqrt(s);
  }
  std::string describe() const { return "box(min " + vec(b.lo) + ", max " + vec(b.hi); }
};

/// 3D: the triangle as a surface patch.
struct TriangleGeom3 {
  Triangle3 t;
  std::array<Vec<3>, 3> v;
  AABB<3> aabb;
  double magnitude = 0;
  double dist(const Vec<3>& x) const { return std::sqrt(t.sqDist(x)); }
  void bounds(const AABB<3>& box, double& lo, double& hi) const {
    convexBounds(*this, box, aabb, lo, hi);
  }
  std::string describe() const { return "triangle(vertices " + vecs(v); }
};

/// 2D: the solid triangle (0 inside).
struct TriangleGeom2 {
  std::array<Vec<2>, 3> v;
  Vec<2> e01, e12, e20;
  double inv01 = 0, inv12 = 0, inv20 = 0, orientation = 0;
  AABB<2> aabb;
  double magnitude = 0;

  static double cross2(const Vec<2>& a, const Vec<2>& b) { return a[0] * b[1] - a[1] * b[0]; }

  double dist(const Vec<2>& x) const {
    if (orientation != 0) {
      const double s0 = cross2(e01, x - v[0]) * orientation;
      const double s1 = cross2(e12, x - v[1]) * orientation;
      const double s2 = cross2(e20, x - v[2]) * orientation;
      if (s0 >= 0 && s1 >= 0 && s2 >= 0) return 0;
    }
    return std::sqrt(std::min({segmentSqDist(x, v[0], e01, inv01),
                               segmentSqDist(x, v[1], e12, inv12),
                               segmentSqDist(x, v[2], e20, inv20)}));
  }
  void bounds(const AABB<2>& box, double& lo, double& hi) const {
    convexBounds(*this, box, aabb, lo, hi);
  }
  std::string describe() const { return "triangle(vertices " + vecs(v); }
};

/// 3D solid tetrahedron (0 inside). Outside, the closest point lies on a face whose plane has x
/// strictly on its outer side, so only those faces are measured.
struct TetrahedronGeom {
  std::array<Vec<3>, 4> v;
  std::array<Triangle3, 4> faces;
  std::array<Vec<3>, 4> outward;  // outward normals (not normalized) of faces[f]
  std::array<Vec<3>, 4> origin;   // a vertex of faces[f]
  bool degenerate = false;
  AABB<3> aabb;
  double magnitude = 0;

  double dist(const Vec<3>& x) const {
    double best = kInf;
    if (degenerate) {  // a flat tetrahedron is the union of its four faces
      for (const auto& f : faces) best = std::min(best, f.sqDist(x));
      return std::sqrt(best);
    }
    bool inside = true;
    for (int f = 0; f < 4; ++f) {
      if (dot(outward[f], x - origin[f]) > 0) {
        inside = false;
        best = std::min(best, faces[f].sqDist(x));
      }
    }
    return inside ? 0.0 : std::sqrt(best);
  }
  void bounds(const AABB<3>& box, double& lo, double& hi) const {
    convexBounds(*this, box, aabb, lo, hi);
  }
  std::string describe() const { return "tetrahedron(vertices " + vecs(v); }
};

// ---------------------------------------------------------------------------------------------
// Nodes.

using detail::LeafNode;

template <int D>
class ConstantNode final : public LeafNode<D> {
 public:
  explicit ConstantNode(double h) : h_(h) {}
  double value(const Vec<D>&) const override { return h_; }
  Interval bounds(const AABB<D>&) const override { return {h_, h_}; }
  double lipschitz(const AABB<D>&) const override { return 0; }
  std::string describe() const override { return "constant " + num(h_); }

 private:
  double h_;
};

/// max(size, grading * dist(x)) for a distance dist that Derived provides, with sound bounds
/// lo <= dist <= hi over boxes from Derived::distBounds: the shared arithmetic of the distance
/// features and the boundary term.
template <int D, class Derived, class Base>
class GradedDistance : public Base {
 public:
  GradedDistance(double size, double grading) : size_(size), grading_(grading) {}

  double value(const Vec<D>& x) const override { return ofDistance(self().dist(x)); }
  Interval bounds(const AABB<D>& box) const override {
    double lo, hi;
    self().distBounds(box, lo, hi);
    return {std::max(size_, grading_ * lo), std::max(size_, grading_ * hi)};
  }
  /// grading (dist is 1-Lipschitz), or 0 where the term is provably the constant size.
  double lipschitz(const AABB<D>& box) const override {
    double lo, hi;
    self().distBounds(box, lo, hi);
    return grading_ * hi <= size_ ? 0.0 : grading_;
  }

 protected:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
  /// The value at a point at distance d.
  double ofDistance(double d) const { return std::max(grading_ * d, size_); }
  double size_, grading_;
};

/// max(size, grading * g.dist(x)).
template <int D, class G>
class Feature final : public GradedDistance<D, Feature<D, G>, LeafNode<D>> {
  using Base = GradedDistance<D, Feature<D, G>, LeafNode<D>>;
  friend Base;

 public:
  Feature(G g, double size, double grading) : Base(size, grading), g_(std::move(g)) {}

  std::string describe() const override {
    return g_.describe() + ", size " + num(this->size_) + ", grading " + num(this->grading_) + ")";
  }

 private:
  double dist(const Vec<D>& x) const { return g_.dist(x); }
  void distBounds(const AABB<D>& box, double& lo, double& hi) const {
    g_.bounds(box, lo, hi);
    const double s = kSlack * (maxAbs(box) + g_.magnitude + hi);
    lo = std::max(0.0, lo - s);
    hi += s;
  }

  G g_;
};

/// max(size, grading * min(distance(x), reach)). value() throws std::logic_error before
/// bindBoundary; bounds() and lipschitz() stay sound without a distance ([size, inf), grading).
///
/// Lipschitz: the exact distance to the boundary is 1-Lipschitz, so the term is grading-Lipschitz;
/// the bound grid approximates that distance and is taken to inherit the constant. (Its
/// multilinear interpolant has each partial derivative bounded by 1; in the worst case its
/// gradient norm can reach sqrt(D), which is why BoundaryDistance's default bounds use sqrt(D).)
template <int D>
class BoundaryNode final : public GradedDistance<D, BoundaryNode<D>, SpacingField<D>> {
  using Base = GradedDistance<D, BoundaryNode<D>, SpacingField<D>>;
  friend Base;
  using Base::grading_;
  using Base::size_;

 public:
  BoundaryNode(double size, double grading) : Base(size, grading) {}

  /// Values above cap do not matter: a distance d decides value() only if grading * d <= cap.
  double boundaryReach(const AABB<D>&, double cap) const override {
    if (grading_ == 0) return 0;  // constant size: the distance never decides the value
    if (std::isinf(cap)) return kInf;
    if (size_ >= cap) return 0;
    return cap / grading_;
  }
  void bindBoundary(const std::shared_ptr<const BoundaryDistance<D>>& distance) override {
    distance_ = distance;
    reach_ = distance_ ? distance_->reach() : kInf;
  }
  bool usesBoundary() const override { return true; }
  double boundaryResolution(double factor) const override {
    return factor * size_ / std::min(1.0, factor * grading_);
  }
  std::string describe() const override {
    return "boundary(size " + num(size_) + ", grading " + num(grading_) + ")";
  }

 private:
  [[noreturn]] static void unbound() {
    throw std::logic_error("boundary feature evaluated before bindBoundary");
  }
  double dist(const Vec<D>& x) const {
    if (!distance_) unbound();
    return std::min(distance_->distance(x), reach_);
  }
  /// value() at n points: the distances in one call.
  void values(const Vec<D>* x, std::size_t n, double* out) const override {
    if (!distance_) unbound();
    distance_->distances(x, n, out);
    for (std::size_t i = 0; i < n; ++i) out[i] = this->ofDistance(std::min(out[i], reach_));
  }
  /// Before bindBoundary nothing is known about the distance: [0, infinity).
  void distBounds(const AABB<D>& box, double& lo, double& hi) const {
    if (!distance_) {
      lo = 0;
      hi = kInf;
      return;
    }
    distance_->bounds(box, lo, hi);
    lo = std::max(0.0, std::min(lo, reach_) - kSlack * (lo + maxAbs(box)));
    hi = std::min(reach_, hi + kSlack * (hi + maxAbs(box)));
  }

  std::shared_ptr<const BoundaryDistance<D>> distance_;
  double reach_ = kInf;
};

/// ls(r) = a N^(-1/3) (4 pi/3)^(1/3) (1 + (r/a)^2)^(5/6), increasing in r.
template <int D>
class PlummerNode final : public LeafNode<D> {
 public:
  PlummerNode(const Vec<D>& center, double stars, double scale)
      : center_(center),
        stars_(stars),
        scale_(scale),
        coef_(scale * kPlummerK0 / std::cbrt(stars)),
        invA2_(1.0 / (scale * scale)) {}

  double value(const Vec<D>& x) const override { return fromSquaredRadius(squaredNorm(x - center_)); }
  Interval bounds(const AABB<D>& box) const override {
    const double rmin = box.distanceTo(center_), rmax = box.farthestDistanceTo(center_);
    return {fromSquaredRadius(rmin * rmin) * (1 - kSlack),
            fromSquaredRadius(rmax * rmax) * (1 + kSlack)};
  }
  /// ls' is increasing in r, so its largest value on the box is at the farthest point.
  double lipschitz(const AABB<D>& box) const override {
    return plummerSpacingDerivative(box.farthestDistanceTo(center_), stars_, scale_) *
           (1 + kSlack);
  }
  std::string describe() const override {
    return "plummer(center " + vec(center_) + ", stars " + num(stars_) + ", scale " +
           num(scale_) + ")";
  }

 private:
  double fromSquaredRadius(double r2) const {
    const double t = 1 + r2 * invA2_;
    return coef_ * std::sqrt(t) * std::cbrt(t);  // t^(5/6) = t^(1/2) t^(1/3)
  }

  Vec<D> center_;
  double stars_, scale_, coef_, invA2_;
};

template <int D>
class MinNode final : public SpacingField<D> {
 public:
  explicit MinNode(std::vector<FieldPtr<D>> children) : children_(std::move(children)) {}

  double value(const Vec<D>& x) const override {
    double v = children_[0]->value(x);
    for (size_t i = 1; i < children_.size(); ++i) v = std::min(v, children_[i]->value(x));
    return v;
  }
  /// Each child's values() over a chunk of the points, then their min in value()'s order: the
  /// same values, and a `boundary` child reads its grid a batch at a time.
  void values(const Vec<D>* x, std::size_t n, double* out) const override {
    constexpr std::size_t kChunk = 64;
    std::array<double, kChunk> child;
    for (std::size_t first = 0; first < n; first += kChunk) {
      const std::size_t m = std::min(kChunk, n - first);
      children_[0]->values(x + first, m, out + first);
      for (size_t c = 1; c < children_.size(); ++c) {
        children_[c]->values(x + first, m, child.data());
        for (std::size_t i = 0; i < m; ++i) out[first + i] = std::min(out[first + i], child[i]);
      }
    }
  }
  Interval bounds(const AABB<D>& box) const override {
    Interval r{kInf, kInf};
    for (const auto& c : children_) {
      const Interval b = c->bounds(box);
      r.lo = std::min(r.lo, b.lo);
      r.hi = std::min(r.hi, b.hi);
    }
    return r;
  }
  /// A child whose lower bound exceeds the least upper bound lies above the child of that bound
  /// everywhere in the box; when only one child is left, the min returns its value exactly. The
  /// children go through overBox in turn, so a min under a min is pruned too. (Measured on
  /// bench/run's graded scene, 1 thread, min of 12 interleaved runs: drawing the candidates of
  /// its graded tiles, 0.328 -> 0.314 s; the boundary grid's reads stay.)
  FieldOverBox<D> overBox(const AABB<D>& box) const override {
    constexpr std::size_t kMostChildren = 8;  // more: the bounds alone
    if (children_.size() > kMostChildren) return {bounds(box), this};
    std::array<FieldOverBox<D>, kMostChildren> over;
    Interval r{kInf, kInf};
    for (size_t i = 0; i < children_.size(); ++i) {
      over[i] = children_[i]->overBox(box);
      r.lo = std::min(r.lo, over[i].bounds.lo);
      r.hi = std::min(r.hi, over[i].bounds.hi);
    }
    const SpacingField<D>* decides = nullptr;
    for (size_t i = 0; i < children_.size(); ++i) {
      if (over[i].bounds.lo > r.hi) continue;
      if (decides) return {r, this};
      decides = over[i].field;
    }
    return {r, decides ? decides : this};
  }
  /// Lemma 2 of the paper, restricted to the children that can attain the minimum in the box:
  /// a child whose lower bound exceeds another child's upper bound is above it everywhere.
  double lipschitz(const AABB<D>& box) const override {
    std::vector<Interval> b(children_.size());
    double minHi = kInf;
    for (size_t i = 0; i < children_.size(); ++i) {
      b[i] = children_[i]->bounds(box);
      minHi = std::min(minHi, b[i].hi);
    }
    double l = 0;
    for (size_t i = 0; i < children_.size(); ++i)
      if (!(b[i].lo > minHi)) l = std::max(l, children_[i]->lipschitz(box));
    return l;
  }
  /// Child i decides value() only where it is below every other child, hence below their upper
  /// bounds over the box: its own cap is min(cap, min_{j != i} hi_j).
  double boundaryReach(const AABB<D>& box, double cap) const override {
    const size_t n = children_.size();
    double first = kInf, second = kInf;  // the two smallest upper bounds
    size_t argFirst = n;
    for (size_t i = 0; i < n; ++i) {
      const double hi = children_[i]->bounds(box).hi;
      if (hi < first) {
        second = first;
        first = hi;
        argFirst = i;
      } else if (hi < second) {
        second = hi;
      }
    }
    double reach = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!children_[i]->usesBoundary() && !children_[i]->usesFeatureSize()) continue;
      const double others = i == argFirst ? second : first;
      reach = std::max(reach, children_[i]->boundaryReach(box, std::min(cap, others)));
    }
    return reach;
  }
  void bindBoundary(const std::shared_ptr<const BoundaryDistance<D>>& distance) override {
    for (auto& c : children_) c->bindBoundary(distance);
  }
  bool usesBoundary() const override {
    for (const auto& c : children_)
      if (c->usesBoundary()) return true;
    return false;
  }
  double boundaryResolution(double factor) const override {
    double s = kInf;
    for (const auto& c : children_) s = std::min(s, c->boundaryResolution(factor));
    return s;
  }
  bool usesFeatureSize() const override {
    for (const auto& c : children_)
      if (c->usesFeatureSize()) return true;
    return false;
  }
  void bindFeatureSize(const std::shared_ptr<const FeatureSizeLattice>& lfs) override {
    for (auto& c : children_) c->bindFeatureSize(lfs);
  }
  double featureSizeFloor() const override {
    double s = kInf;
    for (const auto& c : children_) s = std::min(s, c->featureSizeFloor());
    return s;
  }
  std::string describe() const override {
    std::string s = "min(";
    for (size_t i = 0; i < children_.size(); ++i) s += (i ? ", " : "") + children_[i]->describe();
    return s + ")";
  }

 private:
  std::vector<FieldPtr<D>> children_;
};

template <int D>
class ScaleNode final : public SpacingField<D> {
 public:
  ScaleNode(double by, FieldPtr<D> child) : by_(by), child_(std::move(child)) {}

  double value(const Vec<D>& x) const override { return by_ * child_->value(x); }
  Interval bounds(const AABB<D>& box) const override {
    const Interval b = child_->bounds(box);
    return {by_ * b.lo, by_ * b.hi};
  }
  double lipschitz(const AABB<D>& box) const override { return by_ * child_->lipschitz(box); }
  /// by * child <= cap  <=>  child <= cap / by.
  double boundaryReach(const AABB<D>& box, double cap) const override {
    return child_->boundaryReach(box, cap / by_);
  }
  void bindBoundary(const std::shared_ptr<const BoundaryDistance<D>>& distance) override {
    child_->bindBoundary(distance);
  }
  bool usesBoundary() const override { return child_->usesBoundary(); }
  double boundaryResolution(double factor) const override { return child_->boundaryResolution(by_ * factor); }
  bool usesFeatureSize() const override { return child_->usesFeatureSize(); }
  void bindFeatureSize(const std::shared_ptr<const FeatureSizeLattice>& lfs) override {
    child_->bindFeatureSize(lfs);
  }
  double featureSizeFloor() const override { return child_->featureSizeFloor(); }
  std::string describe() const override {
    return "scale(by " + num(by_) + ", " + child_->describe() + ")";
  }

 private:
  double by_;
  FieldPtr<D> child_;
};

void requireSizeGrading(double size, double grading) {
  requirePositive("size", size);
  requireNonNegative("grading", grading);
}

template <int D, class G>
FieldPtr<D> makeFeature(G g, double size, double grading) {
  requireSizeGrading(size, grading);
  return std::make_unique<Feature<D, G>>(std::move(g), size, grading);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Factories.

template <int D>
FieldPtr<D> makeConstantField(double h) {
  requirePositive("constant", h);
  return std::make_unique<ConstantNode<D>>(h);
}

template <int D>
FieldPtr<D> makePointFeature(const Vec<D>& at, double size, double grading) {
  requireFinite("point 'at'", at);
  PointGeom<D> g;
  g.p = at;
  g.magnitude = maxAbs(at);
  return makeFeature<D>(g, size, grading);
}

template <int D>
FieldPtr<D> makeSegmentFeature(const Vec<D>& from, const Vec<D>& to, double size, double grading) {
  requireFinite("segment 'from'", from);
  requireFinite("segment 'to'", to);
  SegmentGeom<D> g;
  g.a = from;
  g.b = to;
  g.ab = to - from;
  g.invLen2 = inverseSquaredLength(g.ab);
  g.aabb.extend(from);
  g.aabb.extend(to);
  g.magnitude = maxAbs(g.aabb);
  return makeFeature<D>(g, size, grading);
}

template <int D>
FieldPtr<D> makeSphereFeature(const Vec<D>& center, double radius, double size, double grading) {
  requireFinite("sphere 'center'", center);
  requirePositive("radius", radius);
  SphereGeom<D> g;
  g.center = center;
  g.radius = radius;
  g.magnitude = maxAbs(center) + radius;
  return makeFeature<D>(g, size, grading);
}

template <int D>
FieldPtr<D> makeBoxFeature(const AABB<D>& box, double size, double grading) {
  requireFinite("box 'min'", box.lo);
  requireFinite("box 'max'", box.hi);
  if (box.empty())
    throw std::invalid_argument("box 'min' must not exceed 'max', got min " + vec(box.lo) +
                                ", max " + vec(box.hi));
  BoxGeom<D> g;
  g.b = box;
  g.magnitude = maxAbs(box);
  return makeFeature<D>(g, size, grading);
}

template <int D>
FieldPtr<D> makeTriangleFeature(const std::array<Vec<D>, 3>& vertices, double size,
                                double grading) {
  for (const auto& v : vertices) requireFinite("triangle vertex", v);
  AABB<D> aabb;
  for (const auto& v : vertices) aabb.extend(v);
  if constexpr (D == 3) {
    TriangleGeom3 g;
    g.v = vertices;
    g.t = Triangle3(vertices[0], vertices[1], vertices[2]);
    g.aabb = aabb;
    g.magnitude = maxAbs(aabb);
    return makeFeature<3>(g, size, grading);
  } else {
    TriangleGeom2 g;
    g.v = vertices;
    g.e01 = vertices[1] - vertices[0];
    g.e12 = vertices[2] - vertices[1];
    g.e20 = vertices[0] - vertices[2];
    g.inv01 = inverseSquaredLength(g.e01);
    g.inv12 = inverseSquaredLength(g.e12);
    g.inv20 = inverseSquaredLength(g.e20);
    const double area2 = TriangleGeom2::cross2(g.e01, vertices[2] - vertices[0]);
    const double tol = 64 * DBL_EPSILON;
    // A (numerically) degenerate triangle is the union of its edges: skip the inside test.
    const bool flat = !(area2 * area2 > tol * tol * squaredNorm(g.e01) * squaredNorm(g.e20));
    g.orientation = flat ? 0.0 : (area2 > 0 ? 1.0 : -1.0);
    g.aabb = aabb;
    g.magnitude = maxAbs(aabb);
    return makeFeature<2>(g, size, grading);
  }
}

FieldPtr<3> makeTetrahedronFeature(const std::array<Vec<3>, 4>& vertices, double size,
                                   double grading) {
  for (const auto& v : vertices) requireFinite("tetrahedron vertex", v);
  TetrahedronGeom g;
  g.v = vertices;
  for (const auto& v : vertices) g.aabb.extend(v);
  g.magnitude = maxAbs(g.aabb);
  // Face f is opposite vertex f.
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  const Vec<3> e1 = vertices[1] - vertices[0], e2 = vertices[2] - vertices[0],
               e3 = vertices[3] - vertices[0];
  const double det = dot(cross(e1, e2), e3);
  const double tol = 64 * DBL_EPSILON;
  g.degenerate = !(std::abs(det) > tol * norm(e1) * norm(e2) * norm(e3));
  for (int f = 0; f < 4; ++f) {
    const Vec<3>& a = vertices[kFace[f][0]];
    const Vec<3>& b = vertices[kFace[f][1]];
    const Vec<3>& c = vertices[kFace[f][2]];
    g.faces[f] = Triangle3(a, b, c);
    Vec<3> n = cross(b - a, c - a);
    if (dot(n, vertices[f] - a) > 0) n = -1.0 * n;
    g.outward[f] = n;
    g.origin[f] = a;
  }
  return makeFeature<3>(g, size, grading);
}

template <int D>
FieldPtr<D> makeBoundaryFeature(double size, double grading) {
  requireSizeGrading(size, grading);
  return std::make_unique<BoundaryNode<D>>(size, grading);
}

template <int D>
FieldPtr<D> makePlummerField(const Vec<D>& center, double stars, double scale) {
  requireFinite("plummer 'center'", center);
  requirePositive("stars", stars);
  requirePositive("scale", scale);
  return std::make_unique<PlummerNode<D>>(center, stars, scale);
}

template <int D>
FieldPtr<D> makeMinField(std::vector<FieldPtr<D>> children) {
  if (children.empty()) throw std::invalid_argument("min must have at least one child, got none");
  for (const auto& c : children)
    if (!c) throw std::invalid_argument("min child must not be null");
  return std::make_unique<MinNode<D>>(std::move(children));
}

template <int D>
FieldPtr<D> makeScaleField(double by, FieldPtr<D> child) {
  requirePositive("scale 'by'", by);
  if (!child) throw std::invalid_argument("scale child must not be null");
  return std::make_unique<ScaleNode<D>>(by, std::move(child));
}

double plummerSpacing(double r, double stars, double scale) {
  const double u = r / scale;
  return scale * std::cbrt(1.0 / stars) * kPlummerK0 * std::pow(1 + u * u, 5.0 / 6.0);
}

/// With u = r/a and K0 = (4 pi/3)^(1/3):
///   ls(r)  = a N^(-1/3) K0 (1 + u^2)^(5/6)
///   ls'(r) = a N^(-1/3) K0 (5/6) (1 + u^2)^(-1/6) * 2u * (1/a)
///          = N^(-1/3) K0 (5/3) u (1 + u^2)^(-1/6).
/// The constant is (5/3)(4 pi/3)^(1/3) ~ 2.68665; the paper's 40 pi^(1/3)/18 ~ 3.2549 is a slip.
/// ls' is increasing in r: d/du [u (1+u^2)^(-1/6)] = (1+u^2)^(-1/6) - (u^2/3)(1+u^2)^(-7/6)
///   = (1+u^2)^(-7/6) (1 + u^2 - u^2/3) = (1+u^2)^(-7/6) (1 + 2u^2/3) > 0.
/// Hence over a box, ls'(r) is largest at the farthest point from the center.
double plummerSpacingDerivative(double r, double stars, double scale) {
  const double u = r / scale;
  return std::cbrt(1.0 / stars) * kPlummerK0 * (5.0 / 3.0) * u * std::pow(1 + u * u, -1.0 / 6.0);
}

// ---------------------------------------------------------------------------------------------
// Explicit instantiations.

#define WELLSPACED_FIELDS_INSTANTIATE(D)                                                         \
  template FieldPtr<D> makeConstantField<D>(double);                                             \
  template FieldPtr<D> makePointFeature<D>(const Vec<D>&, double, double);                       \
  template FieldPtr<D> makeSegmentFeature<D>(const Vec<D>&, const Vec<D>&, double, double);      \
  template FieldPtr<D> makeSphereFeature<D>(const Vec<D>&, double, double, double);              \
  template FieldPtr<D> makeBoxFeature<D>(const AABB<D>&, double, double);                        \
  template FieldPtr<D> makeTriangleFeature<D>(const std::array<Vec<D>, 3>&, double, double);     \
  template FieldPtr<D> makeBoundaryFeature<D>(double, double);                                   \
  template FieldPtr<D> makePlummerField<D>(const Vec<D>&, double, double);                       \
  template FieldPtr<D> makeMinField<D>(std::vector<FieldPtr<D>>);                                \
  template FieldPtr<D> makeScaleField<D>(double, FieldPtr<D>);

WELLSPACED_FIELDS_INSTANTIATE(2)
WELLSPACED_FIELDS_INSTANTIATE(3)

#undef WELLSPACED_FIELDS_INSTANTIATE

}  // namespace wellspaced
