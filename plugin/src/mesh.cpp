/// @file mesh.cpp
/// @brief Restriction of a tetrahedral mesh to a CSG domain, and the shape measures of a tet.
#include "wellspaced/mesh.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

namespace wellspaced {

namespace {

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot3(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double length(const Point3& a) { return std::sqrt(dot3(a, a)); }

/// The face of a positively oriented tet opposite vertex k, as vertex positions, oriented so its
/// right-hand normal points out of the tet.
constexpr int kOutwardFace[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

Point3 centroidOf(const TetMesh& mesh, const std::array<int, 4>& tet) {
  Point3 c{0, 0, 0};
  for (int v : tet)
    for (int i = 0; i < 3; ++i) c[i] += 0.25 * mesh.vertices[v][i];
  return c;
}

}  // namespace

Circumsphere circumsphere(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  const Point3 u = sub(b, a), v = sub(c, a), w = sub(d, a);
  const Point3 vw = cross(v, w), wu = cross(w, u), uv = cross(u, v);
  const double det = 2 * dot3(u, vw);
  if (det == 0) {
    const double inf = std::numeric_limits<double>::infinity();
    return {{inf, inf, inf}, inf};
  }
  const double uu = dot3(u, u), vv = dot3(v, v), ww = dot3(w, w);
  Point3 offset;
  for (int i = 0; i < 3; ++i) offset[i] = (uu * vw[i] + vv * wu[i] + ww * uv[i]) / det;
  return {{a[0] + offset[0], a[1] + offset[1], a[2] + offset[2]}, length(offset)};
}

double shortestEdge(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  const Point3* p[4] = {&a, &b, &c, &d};
  double shortest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) shortest = std::min(shortest, length(sub(*p[i], *p[j])));
  return shortest;
}

double minDihedralDegrees(const Point3& a, const Point3& b, const Point3& c, const Point3& d) {
  const Point3* p[4] = {&a, &b, &c, &d};
  // Normals of the faces opposite each vertex, all pointing out of the tet (either orientation
  // of abcd: flipping every normal leaves the angles unchanged).
  Point3 normal[4];
  for (int k = 0; k < 4; ++k) {
    const auto& f = kOutwardFace[k];
    normal[k] = cross(sub(*p[f[1]], *p[f[0]]), sub(*p[f[2]], *p[f[0]]));
  }
  // The dihedral angle at the edge shared by the faces opposite k and l is pi minus the angle
  // between their outward normals; atan2 keeps it accurate near 0 and pi.
  double smallest = M_PI;
  for (int k = 0; k < 4; ++k)
    for (int l = k + 1; l < 4; ++l)
      smallest = std::min(smallest, std::atan2(length(cross(normal[k], normal[l])), -dot3(normal[k], normal[l])));
  return smallest * 180 / M_PI;
}

TetMesh restrictToDomain(const TetMesh& mesh, const CsgDomain<3>& domain, KeepRule rule) {
  const std::size_t n = mesh.tets.size();
  std::vector<char> kept(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t t) {
    const auto& v = mesh.tets[t];
    const Point3 at =
        rule == KeepRule::Centroid
            ? centroidOf(mesh, v)
            : circumsphere(mesh.vertices[v[0]], mesh.vertices[v[1]], mesh.vertices[v[2]], mesh.vertices[v[3]]).center;
    kept[t] = domain.contains(Vec<3>{at});
  });
  std::vector<int> index(n, -1);
  TetMesh out;
  out.vertices = mesh.vertices;
  for (std::size_t t = 0; t < n; ++t)
    if (kept[t]) {
      index[t] = int(out.tets.size());
      out.tets.push_back(mesh.tets[t]);
    }
  out.neighbors.resize(out.tets.size());
  for (std::size_t t = 0; t < n; ++t) {
    if (!kept[t]) continue;
    for (int k = 0; k < 4; ++k) {
      const int nb = mesh.neighbors[t][k];
      out.neighbors[index[t]][k] = nb < 0 ? -1 : index[nb];
      if (out.neighbors[index[t]][k] >= 0) continue;
      const auto& v = mesh.tets[t];
      const auto& f = kOutwardFace[k];
      out.boundaryFaces.push_back({v[f[0]], v[f[1]], v[f[2]]});
    }
  }
  out.faceLabels.resize(out.boundaryFaces.size());
  tbb::parallel_for(std::size_t{0}, out.boundaryFaces.size(), [&](std::size_t i) {
    Vec<3> centroid;
    for (int v : out.boundaryFaces[i])
      for (int k = 0; k < 3; ++k) centroid[k] += out.vertices[v][k] / 3;
    out.faceLabels[i] = domain.decidingPrimitive(centroid);
  });
  return out;
}

TetMesh withoutUnusedVertices(const TetMesh& mesh, std::vector<int>* kept) {
  std::vector<int> index(mesh.vertices.size(), -1);
  for (const auto& t : mesh.tets)
    for (int v : t) index[v] = 0;
  for (const auto& f : mesh.boundaryFaces)
    for (int v : f) index[v] = 0;
  TetMesh out;
  if (kept) kept->clear();
  for (std::size_t v = 0; v < index.size(); ++v) {
    if (index[v] < 0) continue;
    index[v] = int(out.vertices.size());
    out.vertices.push_back(mesh.vertices[v]);
    if (kept) kept->push_back(int(v));
  }
  out.tets = mesh.tets;
  for (auto& t : out.tets)
    for (int& v : t) v = index[v];
  out.boundaryFaces = mesh.boundaryFaces;
  for (auto& f : out.boundaryFaces)
    for (int& v : f) v = index[v];
  out.neighbors = mesh.neighbors;
  out.faceLabels = mesh.faceLabels;
  return out;
}

}  // namespace wellspaced
