// Independent tetrahedron geometry for the tests: every formula differs from the library's
// (Cramer's rule for the circumcenter, projections for dihedral angles), so a shared mistake is
// unlikely.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace wellspaced::test {

using P3 = std::array<double, 3>;

inline P3 minus(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline double dotp(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline double det3(const P3& r0, const P3& r1, const P3& r2) {
  return r0[0] * (r1[1] * r2[2] - r1[2] * r2[1]) - r0[1] * (r1[0] * r2[2] - r1[2] * r2[0]) +
         r0[2] * (r1[0] * r2[1] - r1[1] * r2[0]);
}

/// Six times the signed volume: positive when abcd is positively oriented.
inline double orientedVolume6(const P3& a, const P3& b, const P3& c, const P3& d) {
  return det3(minus(b, a), minus(c, a), minus(d, a));
}

/// The circumcenter solving 2 (p_i - a) . x = |p_i|^2 - |a|^2 for p_i = b, c, d by Cramer's rule.
inline P3 circumcenterByCramer(const P3& a, const P3& b, const P3& c, const P3& d) {
  const P3 rows[3] = {minus(b, a), minus(c, a), minus(d, a)};
  P3 rhs;
  for (int i = 0; i < 3; ++i) rhs[i] = 0.5 * (dotp(rows[i], rows[i]));  // relative to a
  const double D = det3(rows[0], rows[1], rows[2]);
  P3 x;
  for (int col = 0; col < 3; ++col) {
    P3 r[3] = {rows[0], rows[1], rows[2]};
    for (int i = 0; i < 3; ++i) r[i][col] = rhs[i];
    x[col] = det3(r[0], r[1], r[2]) / D;
  }
  return {a[0] + x[0], a[1] + x[1], a[2] + x[2]};
}

inline double dist(const P3& a, const P3& b) { return std::sqrt(dotp(minus(a, b), minus(a, b))); }

/// The dihedral angle at edge pq between the planes through r and s: the angle between the
/// components of r - p and s - p orthogonal to the edge (degrees).
inline double dihedralAtEdge(const P3& p, const P3& q, const P3& r, const P3& s) {
  const P3 e = minus(q, p);
  const double ee = dotp(e, e);
  auto orthogonal = [&](const P3& v) {
    const P3 w = minus(v, p);
    const double t = dotp(w, e) / ee;
    return P3{w[0] - t * e[0], w[1] - t * e[1], w[2] - t * e[2]};
  };
  const P3 u = orthogonal(r), v = orthogonal(s);
  const double c = dotp(u, v) / std::sqrt(dotp(u, u) * dotp(v, v));
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180 / M_PI;
}

inline double smallestDihedral(const std::array<P3, 4>& t) {
  double smallest = 180;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      int others[2], n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != i && k != j) others[n++] = k;
      smallest = std::min(smallest, dihedralAtEdge(t[i], t[j], t[others[0]], t[others[1]]));
    }
  return smallest;
}

inline double smallestEdge(const std::array<P3, 4>& t) {
  double e = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) e = std::min(e, dist(t[i], t[j]));
  return e;
}

/// Nearest-rank percentile, computed from a sorted copy.
inline double nearestRank(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  std::size_t k = std::size_t(std::ceil(p / 100 * double(v.size())));
  return v[std::max<std::size_t>(k, 1) - 1];
}

}  // namespace wellspaced::test
