/// @file vec.h
/// @brief Small fixed-size vectors and axis-aligned boxes, templated on the dimension D (2 or 3).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace wellspaced {

/// A point or direction in R^D (units: scene length units).
template <int D>
struct Vec {
  std::array<double, D> c{};

  double& operator[](int i) { return c[i]; }
  double operator[](int i) const { return c[i]; }

  static Vec filled(double v) {
    Vec r;
    r.c.fill(v);
    return r;
  }
  friend Vec operator+(Vec a, const Vec& b) {
    for (int i = 0; i < D; ++i) a.c[i] += b.c[i];
    return a;
  }
  friend Vec operator-(Vec a, const Vec& b) {
    for (int i = 0; i < D; ++i) a.c[i] -= b.c[i];
    return a;
  }
  friend Vec operator*(double s, Vec a) {
    for (int i = 0; i < D; ++i) a.c[i] *= s;
    return a;
  }
  friend Vec operator*(Vec a, double s) { return s * a; }
  friend bool operator==(const Vec& a, const Vec& b) { return a.c == b.c; }
};

template <int D>
double dot(const Vec<D>& a, const Vec<D>& b) {
  double s = 0;
  for (int i = 0; i < D; ++i) s += a[i] * b[i];
  return s;
}
template <int D>
double squaredNorm(const Vec<D>& a) {
  return dot(a, a);
}
template <int D>
double norm(const Vec<D>& a) {
  return std::sqrt(squaredNorm(a));
}
template <int D>
double distance(const Vec<D>& a, const Vec<D>& b) {
  return norm(a - b);
}

/// A closed axis-aligned box [lo, hi]. An empty box has lo > hi in some axis.
template <int D>
struct AABB {
  Vec<D> lo = Vec<D>::filled(std::numeric_limits<double>::infinity());
  Vec<D> hi = Vec<D>::filled(-std::numeric_limits<double>::infinity());

  bool empty() const {
    for (int i = 0; i < D; ++i)
      if (!(lo[i] <= hi[i])) return true;
    return false;
  }
  Vec<D> center() const { return 0.5 * (lo + hi); }
  Vec<D> extent() const { return hi - lo; }
  double maxExtent() const {
    double m = 0;
    for (int i = 0; i < D; ++i) m = std::max(m, hi[i] - lo[i]);
    return m;
  }
  /// Half the length of the diagonal: every point of the box is this close to center().
  double halfDiagonal() const { return 0.5 * norm(extent()); }
  double volume() const {
    double v = 1;
    for (int i = 0; i < D; ++i) v *= std::max(0.0, hi[i] - lo[i]);
    return v;
  }
  bool contains(const Vec<D>& x) const {
    for (int i = 0; i < D; ++i)
      if (x[i] < lo[i] || x[i] > hi[i]) return false;
    return true;
  }
  void extend(const Vec<D>& x) {
    for (int i = 0; i < D; ++i) {
      lo[i] = std::min(lo[i], x[i]);
      hi[i] = std::max(hi[i], x[i]);
    }
  }
  void extend(const AABB& b) {
    extend(b.lo);
    extend(b.hi);
  }
  AABB expanded(double r) const { return {lo - Vec<D>::filled(r), hi + Vec<D>::filled(r)}; }
  AABB intersection(const AABB& b) const {
    AABB r;
    for (int i = 0; i < D; ++i) {
      r.lo[i] = std::max(lo[i], b.lo[i]);
      r.hi[i] = std::min(hi[i], b.hi[i]);
    }
    return r;
  }
  /// Euclidean distance from x to the solid box (0 inside).
  double distanceTo(const Vec<D>& x) const {
    double s = 0;
    for (int i = 0; i < D; ++i) {
      const double d = std::max({lo[i] - x[i], 0.0, x[i] - hi[i]});
      s += d * d;
    }
    return std::sqrt(s);
  }
  /// Euclidean distance between two closed boxes (0 if they meet).
  double distanceTo(const AABB& b) const {
    double s = 0;
    for (int i = 0; i < D; ++i) {
      const double d = std::max({lo[i] - b.hi[i], 0.0, b.lo[i] - hi[i]});
      s += d * d;
    }
    return std::sqrt(s);
  }
  /// Largest distance from x to a point of the box.
  double farthestDistanceTo(const Vec<D>& x) const {
    double s = 0;
    for (int i = 0; i < D; ++i) {
      const double d = std::max(std::abs(x[i] - lo[i]), std::abs(x[i] - hi[i]));
      s += d * d;
    }
    return std::sqrt(s);
  }
};

}  // namespace wellspaced
