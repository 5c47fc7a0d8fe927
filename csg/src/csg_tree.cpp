#include "wellspaced/csg/csg_tree.h"

#include <algorithm>
#include <cassert>

namespace wellspaced {

namespace {

/// Where x lies against a box: the squared distance to it (0 unless x is outside) and the largest
/// signed excess over its faces (minus the distance to the nearest face inside).
struct BoxExcess {
  double outside2 = 0;
  double inside = -std::numeric_limits<double>::infinity();
};

template <int D>
BoxExcess boxExcess(const AABB<D>& b, const Vec<D>& x) {
  BoxExcess e;
  for (int i = 0; i < D; ++i) {
    const double d = std::max(b.lo[i] - x[i], x[i] - b.hi[i]);
    if (d > 0) e.outside2 += d * d;
    e.inside = std::max(e.inside, d);
  }
  return e;
}

template <int D>
double boxSignedDistance(const AABB<D>& b, const Vec<D>& x) {
  // Outside: Euclidean distance to the box; inside: minus the distance to the nearest face.
  const BoxExcess e = boxExcess(b, x);
  return e.outside2 > 0 ? std::sqrt(e.outside2) : std::min(e.inside, 0.0);
}

template <int D>
void collectPrimitives(CsgNode<D>& node, std::vector<const CsgNode<D>*>& out) {
  if (node.op == CsgOp::Box || node.op == CsgOp::Sphere) {
    node.primitiveId = static_cast<int>(out.size());
    out.push_back(&node);
    return;
  }
  for (auto& c : node.children) collectPrimitives(c, out);
}

template <int D>
AABB<D> nodeBounds(const CsgNode<D>& n) {
  switch (n.op) {
    case CsgOp::Box:
      return n.box;
    case CsgOp::Sphere:
      return AABB<D>{n.center, n.center}.expanded(n.radius);
    case CsgOp::Union: {
      AABB<D> b;
      for (const auto& c : n.children) b.extend(nodeBounds(c));
      return b;
    }
    case CsgOp::Intersection: {
      AABB<D> b = nodeBounds(n.children.front());
      for (size_t i = 1; i < n.children.size(); ++i) b = b.intersection(nodeBounds(n.children[i]));
      return b.empty() ? AABB<D>{} : b;
    }
    case CsgOp::Difference:
      return nodeBounds(n.children.front());
  }
  return {};
}

/// Whether nodeValue is the exact signed distance of the node's set: inside (`inside`) or outside.
/// Inside an intersection, or a difference A - B, the distance to the complement is the min of
/// the distances to the complements of the operands (A's) and to the subtrahends B; outside a
/// union, the min of the distances to the operands. The other cases are bounds only.
template <int D>
bool exactOn(const CsgNode<D>& n, bool inside) {
  if (n.op == CsgOp::Box || n.op == CsgOp::Sphere) return true;
  if (n.children.empty()) return false;
  if (n.children.size() == 1) return exactOn(n.children.front(), inside);
  switch (n.op) {
    case CsgOp::Union:
      return !inside && std::all_of(n.children.begin(), n.children.end(), [](const auto& c) { return exactOn(c, false); });
    case CsgOp::Intersection:
      return inside && std::all_of(n.children.begin(), n.children.end(), [](const auto& c) { return exactOn(c, true); });
    case CsgOp::Difference:
      return inside && exactOn(n.children.front(), true) &&
             std::all_of(n.children.begin() + 1, n.children.end(), [](const auto& c) { return exactOn(c, false); });
    default:
      return false;
  }
}

/// primitiveSignedDistance's body, for nodeValue: the exported function is interposable in a
/// shared library, so the compiler would not inline it there, and signedBound runs for every
/// voxel of the boundary's band and every candidate near it.
template <int D>
double primitiveDistance(const CsgNode<D>& p, const Vec<D>& x) {
  if (p.op == CsgOp::Sphere) return distance(x, p.center) - p.radius;
  assert(p.op == CsgOp::Box);
  return boxSignedDistance(p.box, x);
}

/// A node's value and, with kPrimitive, the primitive it comes from: min and max pass one
/// child's value through. signedBound carries the value alone (measured on bench/run's graded
/// scene with sizes halved, 6 interleaved runs: grid phase 0.115 -> 0.111 s against carrying the
/// primitive too).
template <bool kPrimitive>
struct Decided {
  double value;
  int primitive;
};
template <>
struct Decided<false> {
  double value;
};

template <bool kPrimitive>
Decided<kPrimitive> decided(double value, int primitive) {
  if constexpr (kPrimitive)
    return {value, primitive};
  else
    return {value};
}

template <bool kPrimitive, int D>
Decided<kPrimitive> nodeValue(const CsgNode<D>& n, const Vec<D>& x) {
  switch (n.op) {
    case CsgOp::Box:
    case CsgOp::Sphere:
      return decided<kPrimitive>(primitiveDistance(n, x), n.primitiveId);
    case CsgOp::Union: {
      Decided<kPrimitive> v = decided<kPrimitive>(std::numeric_limits<double>::infinity(), -1);
      for (const auto& c : n.children)
        if (const auto d = nodeValue<kPrimitive>(c, x); d.value < v.value) v = d;
      return v;
    }
    case CsgOp::Intersection: {
      Decided<kPrimitive> v = decided<kPrimitive>(-std::numeric_limits<double>::infinity(), -1);
      for (const auto& c : n.children)
        if (const auto d = nodeValue<kPrimitive>(c, x); d.value > v.value) v = d;
      return v;
    }
    case CsgOp::Difference: {
      Decided<kPrimitive> v = nodeValue<kPrimitive>(n.children.front(), x);
      for (size_t i = 1; i < n.children.size(); ++i)
        if (const auto d = nodeValue<kPrimitive>(n.children[i], x); -d.value > v.value) {
          v = d;
          v.value = -d.value;
        }
      return v;
    }
  }
  return decided<kPrimitive>(0, -1);
}

/// @brief Whether nodeValue<false>(n, x).value <= 0 (strict: < 0), for x of finite coordinates,
/// as a predicate: the same comparisons of the same primitive values, but a difference reads its
/// subtrahends only where its minuend holds x, a union stops at its first child that holds it,
/// and a box needs no square root (its value is positive exactly where the sum of its squared
/// excesses is). The filter asks for the membership of every candidate near the boundary.
template <int D>
bool nodeHolds(const CsgNode<D>& n, const Vec<D>& x, bool strict) {
  switch (n.op) {
    case CsgOp::Box: {
      // boxSignedDistance: sqrt(outside2) > 0 where outside2 > 0, else min(inside, 0).
      const BoxExcess e = boxExcess(n.box, x);
      return !(e.outside2 > 0) && (!strict || e.inside < 0);
    }
    case CsgOp::Sphere: {
      // The value sqrt(d2) - r has the sign of fl(sqrt(d2)) - r (a rounded difference keeps
      // its sign), and fl(sqrt(d2)) is within half an ulp of sqrt(d2): where d2 and r^2 (rounded
      // both) differ by more than 1e-12 of r^2, they decide the sign alone, without the square
      // root; r^2 is kept well above the smallest normal double, where it rounds no coarser.
      const double d2 = squaredNorm(x - n.center), r2 = n.radius * n.radius;
      if (r2 > 1e-280) {
        if (d2 < r2 * (1 - 1e-12)) return true;
        if (d2 > r2 * (1 + 1e-12)) return false;
      }
      const double value = std::sqrt(d2) - n.radius;
      return strict ? value < 0 : value <= 0;
    }
    case CsgOp::Union:  // the min
      return std::any_of(n.children.begin(), n.children.end(), [&](const auto& c) { return nodeHolds(c, x, strict); });
    case CsgOp::Intersection:  // the max
      return std::all_of(n.children.begin(), n.children.end(), [&](const auto& c) { return nodeHolds(c, x, strict); });
    case CsgOp::Difference:  // max(first, -others): -d <= 0 where d is not < 0, -d < 0 where d is not <= 0
      return nodeHolds(n.children.front(), x, strict) &&
             std::none_of(n.children.begin() + 1, n.children.end(), [&](const auto& c) { return nodeHolds(c, x, !strict); });
  }
  return !strict;  // nodeValue's 0
}

/// nodeValue<false> at a batch of points (CsgDomain::signedBounds).
template <int D>
void nodeValues(const CsgNode<D>& node, const typename CsgDomain<D>::Batch& x,
                std::array<double, CsgDomain<D>::kBatch>& out) {
  constexpr int n = CsgDomain<D>::kBatch;
  std::array<double, n> d;
  switch (node.op) {
    case CsgOp::Box:
    case CsgOp::Sphere:
      for (int i = 0; i < n; ++i) out[i] = primitiveDistance(node, x[i]);
      return;
    case CsgOp::Union:
      out.fill(std::numeric_limits<double>::infinity());
      for (const auto& c : node.children) {
        nodeValues(c, x, d);
        for (int i = 0; i < n; ++i) out[i] = d[i] < out[i] ? d[i] : out[i];
      }
      return;
    case CsgOp::Intersection:
      out.fill(-std::numeric_limits<double>::infinity());
      for (const auto& c : node.children) {
        nodeValues(c, x, d);
        for (int i = 0; i < n; ++i) out[i] = d[i] > out[i] ? d[i] : out[i];
      }
      return;
    case CsgOp::Difference:
      nodeValues(node.children.front(), x, out);
      for (std::size_t c = 1; c < node.children.size(); ++c) {
        nodeValues(node.children[c], x, d);
        for (int i = 0; i < n; ++i) out[i] = -d[i] > out[i] ? -d[i] : out[i];
      }
      return;
  }
  out.fill(0);
}

}  // namespace

template <int D>
double primitiveSignedDistance(const CsgNode<D>& p, const Vec<D>& x) {
  return primitiveDistance(p, x);
}

template <int D>
CsgDomain<D>::CsgDomain(CsgNode<D> root) : root_(std::move(root)) {
  collectPrimitives(root_, primitives_);
  bounds_ = nodeBounds(root_);
  exactInside_ = exactOn(root_, true);
}

template <int D>
double CsgDomain<D>::signedBound(const Vec<D>& x) const {
  return nodeValue<false>(root_, x).value;
}

template <int D>
bool CsgDomain<D>::contains(const Vec<D>& x) const {
  return nodeHolds(root_, x, false);
}

template <int D>
void CsgDomain<D>::signedBounds(const Batch& x, std::array<double, kBatch>& out) const {
  nodeValues(root_, x, out);
}

template <int D>
int CsgDomain<D>::decidingPrimitive(const Vec<D>& x) const {
  return nodeValue<true>(root_, x).primitive;
}

template <int D>
BoxClass CsgDomain<D>::classify(const AABB<D>& box) const {
  const double v = signedBound(box.center());
  const double r = box.halfDiagonal();
  if (v > r) return BoxClass::Outside;
  if (v < -r) return BoxClass::Inside;
  return BoxClass::Boundary;
}

template <int D>
double CsgDomain<D>::boundaryMeasureBound() const {
  double sum = 0;
  for (const auto* p : primitives_) {
    if (p->op == CsgOp::Sphere) {
      sum += D == 3 ? 4 * M_PI * p->radius * p->radius : 2 * M_PI * p->radius;
    } else {
      const Vec<D> e = p->box.extent();
      sum += D == 3 ? 2 * (e[0] * e[1] + e[1] * e[D - 1] + e[0] * e[D - 1]) : 2 * (e[0] + e[1]);
    }
  }
  return sum;
}

template class CsgDomain<2>;
template class CsgDomain<3>;
template double primitiveSignedDistance<2>(const CsgNode<2>&, const Vec<2>&);
template double primitiveSignedDistance<3>(const CsgNode<3>&, const Vec<3>&);

}  // namespace wellspaced
