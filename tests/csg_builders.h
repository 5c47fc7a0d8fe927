// CSG construction helpers and an independent membership oracle shared by the tests.
#pragma once

#include <vector>

#include "wellspaced/csg/csg_tree.h"

namespace wellspaced::test {

inline Vec<3> v3(double x, double y, double z) { return Vec<3>{{x, y, z}}; }

template <int D>
CsgNode<D> makeBox(const Vec<D>& lo, const Vec<D>& hi) {
  CsgNode<D> n;
  n.op = CsgOp::Box;
  n.box = {lo, hi};
  return n;
}

template <int D>
CsgNode<D> makeSphere(const Vec<D>& c, double r) {
  CsgNode<D> n;
  n.op = CsgOp::Sphere;
  n.center = c;
  n.radius = r;
  return n;
}

template <int D>
CsgNode<D> makeOp(CsgOp op, std::vector<CsgNode<D>> children) {
  CsgNode<D> n;
  n.op = op;
  n.children = std::move(children);
  return n;
}

/// Closed (or open) membership of a CSG expression decided from the definitions of the
/// primitives, without signed distances.
template <int D>
bool member(const CsgNode<D>& n, const Vec<D>& x, bool closed) {
  switch (n.op) {
    case CsgOp::Box:
      for (int i = 0; i < D; ++i)
        if (closed ? (x[i] < n.box.lo[i] || x[i] > n.box.hi[i]) : (x[i] <= n.box.lo[i] || x[i] >= n.box.hi[i]))
          return false;
      return true;
    case CsgOp::Sphere: {
      double s = 0;
      for (int i = 0; i < D; ++i) s += (x[i] - n.center[i]) * (x[i] - n.center[i]);
      return closed ? s <= n.radius * n.radius : s < n.radius * n.radius;
    }
    case CsgOp::Union:
      for (const auto& c : n.children)
        if (member(c, x, closed)) return true;
      return false;
    case CsgOp::Intersection:
      for (const auto& c : n.children)
        if (!member(c, x, closed)) return false;
      return true;
    case CsgOp::Difference:
      if (!member(n.children.front(), x, closed)) return false;
      for (size_t i = 1; i < n.children.size(); ++i)
        if (member(n.children[i], x, !closed)) return false;
      return true;
  }
  return false;
}

}  // namespace wellspaced::test
