#include "wellspaced/csg/sharp_features.h"

#include <algorithm>
#include <cmath>

namespace wellspaced {

namespace {

constexpr double kTwoPi = 2 * M_PI;

Vec<3> axisVector(int axis) {
  Vec<3> e;
  e[axis] = 1;
  return e;
}

Vec<3> cross(const Vec<3>& a, const Vec<3>& b) {
  return Vec<3>{{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}

/// A primitive surface: a whole plane x[axis] = coordinate (a box face, clipped by its box only
/// through the wedge test) or a sphere.
struct Surface {
  SurfaceId id;
  bool isSphere = false;
  int axis = 0;
  double coordinate = 0, sign = 1;  ///< plane x[axis] = coordinate, outward normal sign * e_axis
  Vec<3> center;
  double radius = 0;
  AABB<3> box;  ///< the face's rectangle (degenerate in axis), for box faces

  Vec<3> normal(const Vec<3>& x) const {
    if (!isSphere) return sign * axisVector(axis);
    const Vec<3> d = x - center;
    return (1 / norm(d)) * d;
  }
};

std::vector<Surface> surfacesOf(const CsgDomain<3>& domain) {
  std::vector<Surface> out;
  for (const CsgNode<3>* p : domain.primitives()) {
    if (p->op == CsgOp::Sphere) {
      Surface s;
      s.id = {p->primitiveId, -1};
      s.isSphere = true;
      s.center = p->center;
      s.radius = p->radius;
      out.push_back(s);
      continue;
    }
    for (int face = 0; face < 6; ++face) {
      Surface s;
      s.id = {p->primitiveId, face};
      s.axis = face / 2;
      s.sign = face % 2 ? 1 : -1;
      s.coordinate = face % 2 ? p->box.hi[s.axis] : p->box.lo[s.axis];
      s.box = p->box;
      s.box.lo[s.axis] = s.box.hi[s.axis] = s.coordinate;
      out.push_back(s);
    }
  }
  return out;
}

/// Solutions t in [0, 2 pi) of A cos t + B sin t = K.
void solveTrig(double A, double B, double K, std::vector<double>& out) {
  const double R = std::hypot(A, B);
  if (R == 0 || std::abs(K) > R) return;
  const double phase = std::atan2(B, A), spread = std::acos(std::clamp(K / R, -1.0, 1.0));
  for (double t : {phase + spread, phase - spread}) out.push_back(t - kTwoPi * std::floor(t / kTwoPi));
}

/// Parameters where the curve crosses a surface.
void crossings(const CreaseCurve& c, const Surface& s, std::vector<double>& out) {
  if (c.kind == CreaseCurve::Kind::Segment) {
    const Vec<3> w = c.to - c.from;
    if (!s.isSphere) {
      if (w[s.axis] != 0) out.push_back((s.coordinate - c.from[s.axis]) / w[s.axis]);
      return;
    }
    const Vec<3> m = c.from - s.center;
    const double a = dot(w, w), b = 2 * dot(w, m), k = dot(m, m) - s.radius * s.radius;
    const double disc = b * b - 4 * a * k;
    if (a == 0 || disc < 0) return;
    out.push_back((-b - std::sqrt(disc)) / (2 * a));
    out.push_back((-b + std::sqrt(disc)) / (2 * a));
    return;
  }
  if (!s.isSphere) {
    solveTrig(c.radius * c.u[s.axis], c.radius * c.v[s.axis], s.coordinate - c.center[s.axis], out);
    return;
  }
  const Vec<3> m = c.center - s.center;
  solveTrig(2 * c.radius * dot(m, c.u), 2 * c.radius * dot(m, c.v),
            s.radius * s.radius - dot(m, m) - c.radius * c.radius, out);
}

/// The curves along which two surfaces cross (candidates; most are not creases).
void candidateCurves(const Surface& a, const Surface& b, std::vector<CreaseCurve>& out) {
  CreaseCurve c;
  c.surfaces = {a.id, b.id};
  if (!a.isSphere && !b.isSphere) {
    if (a.axis == b.axis) return;  // parallel planes: no transversal curve
    const int along = 3 - a.axis - b.axis;
    // The line lies on both faces only where each face's rectangle holds it.
    if (b.coordinate < a.box.lo[b.axis] || b.coordinate > a.box.hi[b.axis]) return;
    if (a.coordinate < b.box.lo[a.axis] || a.coordinate > b.box.hi[a.axis]) return;
    const double lo = std::max(a.box.lo[along], b.box.lo[along]);
    const double hi = std::min(a.box.hi[along], b.box.hi[along]);
    if (!(hi > lo)) return;
    c.kind = CreaseCurve::Kind::Segment;
    c.from[a.axis] = c.to[a.axis] = a.coordinate;
    c.from[b.axis] = c.to[b.axis] = b.coordinate;
    c.from[along] = lo;
    c.to[along] = hi;
    c.t0 = 0;
    c.t1 = 1;
    out.push_back(c);
    return;
  }
  c.kind = CreaseCurve::Kind::Arc;
  c.t0 = 0;
  c.t1 = kTwoPi;
  if (a.isSphere != b.isSphere) {
    const Surface& plane = a.isSphere ? b : a;
    const Surface& sphere = a.isSphere ? a : b;
    const double d = plane.coordinate - sphere.center[plane.axis];
    if (std::abs(d) >= sphere.radius) return;
    c.center = sphere.center;
    c.center[plane.axis] = plane.coordinate;
    c.radius = std::sqrt(sphere.radius * sphere.radius - d * d);
    c.u = axisVector((plane.axis + 1) % 3);
    c.v = axisVector((plane.axis + 2) % 3);
    out.push_back(c);
    return;
  }
  const Vec<3> axis = b.center - a.center;
  const double d = norm(axis);
  if (!(d > std::abs(a.radius - b.radius) && d < a.radius + b.radius)) return;
  const Vec<3> n = (1 / d) * axis;
  const double h = (d * d + a.radius * a.radius - b.radius * b.radius) / (2 * d);
  c.center = a.center + h * n;
  c.radius = std::sqrt(a.radius * a.radius - h * h);
  const Vec<3> helper = std::abs(n[0]) < 0.9 ? axisVector(0) : axisVector(1);
  const Vec<3> u = cross(n, helper);
  c.u = (1 / norm(u)) * u;
  c.v = cross(n, c.u);
  out.push_back(c);
}

/// Whether x, on both surfaces, is a crease of the domain: of the four wedges around the curve,
/// one or three (or two opposite ones) are inside.
bool isCrease(const CsgDomain<3>& domain, const Surface& a, const Surface& b, const Vec<3>& x, double eps) {
  const Vec<3> na = a.normal(x), nb = b.normal(x);
  if (std::abs(dot(na, nb)) > 1 - 1e-9) return false;  // tangent surfaces: no wedge
  bool inside[2][2];
  int count = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const Vec<3> y = x + eps * ((i ? 1.0 : -1.0) * na + (j ? 1.0 : -1.0) * nb);
      inside[i][j] = domain.contains(y);
      count += inside[i][j];
    }
  if (count == 1 || count == 3) return true;
  return count == 2 && inside[0][0] == inside[1][1];
}

}  // namespace

Vec<3> CreaseCurve::point(double t) const {
  if (kind == Kind::Segment) return from + t * (to - from);
  return center + radius * (std::cos(t) * u + std::sin(t) * v);
}

double CreaseCurve::length() const {
  return kind == Kind::Segment ? (t1 - t0) * distance(from, to) : (t1 - t0) * radius;
}

Vec<3> CreaseCurve::pointAtLength(double s) const {
  const double l = length();
  return point(l > 0 ? t0 + (t1 - t0) * (s / l) : t0);
}

SharpFeatures findSharpFeatures(const CsgDomain<3>& domain, double relativeTolerance) {
  SharpFeatures result;
  const AABB<3> bounds = domain.bounds();
  if (bounds.empty()) return result;
  const double size = bounds.maxExtent();
  const double tol = relativeTolerance * size;
  const double eps = 1e-7 * size;  // wedge offset: far above rounding, far below any feature
  // Where a curve is tangent to a surface its two crossings are accurate to about the square
  // root of the rounding only (1e-8 relative): pieces shorter than this and ends closer than it
  // are one point, so a tangency makes one corner, not two a hair apart.
  const double pointTol = std::max(tol, eps);
  const std::vector<Surface> surfaces = surfacesOf(domain);

  auto sameCurve = [&](const CreaseCurve& a, const CreaseCurve& b) {
    if (a.kind != b.kind) return false;
    const Vec<3> a0 = a.point(a.t0), a1 = a.point(a.t1), b0 = b.point(b.t0), b1 = b.point(b.t1);
    const Vec<3> am = a.point(0.5 * (a.t0 + a.t1)), bm = b.point(0.5 * (b.t0 + b.t1));
    return distance(am, bm) <= tol && ((distance(a0, b0) <= tol && distance(a1, b1) <= tol) ||
                                       (distance(a0, b1) <= tol && distance(a1, b0) <= tol));
  };
  auto addCorner = [&](const Vec<3>& x) {
    for (const Vec<3>& c : result.corners)
      if (distance(c, x) <= pointTol) return;
    result.corners.push_back(x);
  };

  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    for (std::size_t j = i + 1; j < surfaces.size(); ++j) {
      std::vector<CreaseCurve> candidates;
      candidateCurves(surfaces[i], surfaces[j], candidates);
      for (const CreaseCurve& curve : candidates) {
        // Cut at every crossing with any surface; a piece's status is its midpoint's.
        std::vector<double> cuts;
        for (const Surface& s : surfaces) crossings(curve, s, cuts);
        const bool closed = curve.kind == CreaseCurve::Kind::Arc;
        std::vector<double> ts;
        for (double t : cuts)  // a closed curve's cut may fall on its seam t = 0
          if (closed ? t >= 0 && t < kTwoPi : t > curve.t0 && t < curve.t1) ts.push_back(t);
        std::sort(ts.begin(), ts.end());
        if (!closed) {
          ts.insert(ts.begin(), curve.t0);
          ts.push_back(curve.t1);
        } else if (ts.empty()) {
          ts = {0.0, kTwoPi};
        } else {
          ts.push_back(ts.front() + kTwoPi);  // the piece that wraps around
        }
        for (std::size_t k = 0; k + 1 < ts.size(); ++k) {
          CreaseCurve piece = curve;
          piece.t0 = ts[k];
          piece.t1 = ts[k + 1];
          if (piece.length() <= pointTol) continue;
          if (!isCrease(domain, surfaces[i], surfaces[j], piece.point(0.5 * (ts[k] + ts[k + 1])), eps)) continue;
          bool duplicate = false;  // the same piece found from another pair of coincident surfaces
          for (const CreaseCurve& c : result.creases) duplicate = duplicate || sameCurve(c, piece);
          if (!duplicate) result.creases.push_back(piece);
        }
      }
    }
  }

  // Corners: the ends of pieces, except where exactly two pieces continue each other smoothly
  // (a crossing that changed nothing along the crease).
  struct End {
    Vec<3> x, tangent;
  };
  std::vector<End> ends;
  for (const CreaseCurve& c : result.creases) {
    if (c.kind == CreaseCurve::Kind::Arc && c.t1 - c.t0 >= kTwoPi - 1e-12) continue;
    const double dt = 1e-6 * (c.t1 - c.t0);
    for (double t : {c.t0, c.t1}) {
      const Vec<3> d = c.point(t == c.t0 ? t + dt : t - dt) - c.point(t);
      ends.push_back({c.point(t), (1 / norm(d)) * d});
    }
  }
  for (std::size_t a = 0; a < ends.size(); ++a) {
    std::vector<std::size_t> meeting;
    for (std::size_t b = 0; b < ends.size(); ++b)
      if (distance(ends[a].x, ends[b].x) <= pointTol) meeting.push_back(b);
    const bool smooth = meeting.size() == 2 &&
                        dot(ends[meeting[0]].tangent, ends[meeting[1]].tangent) < -1 + 1e-6;
    if (!smooth) addCorner(ends[a].x);
  }
  return result;
}

}  // namespace wellspaced
