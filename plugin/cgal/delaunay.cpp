/// @file delaunay.cpp
/// @brief The project's only CGAL translation unit: Delaunay tetrahedralization of a point set
///        with CGAL's (TBB-parallel) Delaunay_triangulation_3, and Delaunay triangulation in the
///        plane, exported as plain arrays.
#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_triangulation_3.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_cell_base_with_info_3.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_3.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>

#include "wellspaced/mesh.h"

namespace wellspaced {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_3<int, Kernel>;  // info: input index
using CellBase =
    CGAL::Triangulation_cell_base_with_info_3<int, Kernel, CGAL::Delaunay_triangulation_cell_base_3<Kernel>>;
// One concurrent data structure serves both modes: with a lock grid the insertion is parallel,
// without one it is sequential.
using Tds = CGAL::Triangulation_data_structure_3<VertexBase, CellBase, CGAL::Parallel_tag>;
using Delaunay = CGAL::Delaunay_triangulation_3<Kernel, Tds>;
using Delaunay2 = CGAL::Delaunay_triangulation_2<
    Kernel, CGAL::Triangulation_data_structure_2<CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>>>;

/// The 12 even permutations of (0, 1, 2, 3): they keep a tet's orientation.
constexpr int kEvenPermutations[12][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 0, 3, 2},
                                          {1, 2, 0, 3}, {1, 3, 2, 0}, {2, 0, 1, 3}, {2, 1, 3, 0},
                                          {2, 3, 0, 1}, {3, 0, 2, 1}, {3, 1, 0, 2}, {3, 2, 1, 0}};

/// Rotate each tet (with its neighbors) to its lexicographically smallest even permutation, then
/// sort the tets: an order that depends on the triangulation only, not on how it was built.
void canonicalize(TetMesh& mesh) {
  const std::size_t n = mesh.tets.size();
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t t) {
    const std::array<int, 4> v = mesh.tets[t], nb = mesh.neighbors[t];
    const int* best = kEvenPermutations[0];
    for (const auto& p : kEvenPermutations)
      if (std::array<int, 4>{v[p[0]], v[p[1]], v[p[2]], v[p[3]]} <
          std::array<int, 4>{v[best[0]], v[best[1]], v[best[2]], v[best[3]]})
        best = p;
    for (int k = 0; k < 4; ++k) {
      mesh.tets[t][k] = v[best[k]];
      mesh.neighbors[t][k] = nb[best[k]];
    }
  });
  // Sort by the vertex tuple: a counting sort by the first (smallest) vertex, then each of these
  // small buckets by the rest.
  const std::size_t vertices = mesh.vertices.size();
  std::vector<int> start(vertices + 1, 0), order(n), rank(n);
  for (const auto& t : mesh.tets) ++start[t[0] + 1];
  for (std::size_t v = 0; v < vertices; ++v) start[v + 1] += start[v];
  std::vector<int> next(start.begin(), start.end() - 1);
  for (std::size_t t = 0; t < n; ++t) order[next[mesh.tets[t][0]]++] = int(t);
  tbb::parallel_for(std::size_t{0}, vertices, [&](std::size_t v) {
    std::sort(order.begin() + start[v], order.begin() + start[v + 1],
              [&](int a, int b) { return mesh.tets[a] < mesh.tets[b]; });
  });
  for (std::size_t i = 0; i < n; ++i) rank[order[i]] = int(i);
  std::vector<std::array<int, 4>> tets(n), neighbors(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    tets[i] = mesh.tets[order[i]];
    for (int k = 0; k < 4; ++k) {
      const int nb = mesh.neighbors[order[i]][k];
      neighbors[i][k] = nb < 0 ? -1 : rank[nb];
    }
  });
  mesh.tets = std::move(tets);
  mesh.neighbors = std::move(neighbors);
}

}  // namespace

TetMesh delaunayTetrahedralize(const std::vector<Point3>& points, int threads) {
  TetMesh mesh;
  mesh.vertices = points;
  std::vector<std::pair<Kernel::Point_3, int>> input(points.size());
  CGAL::Bbox_3 box;
  for (std::size_t i = 0; i < points.size(); ++i) {
    input[i] = {Kernel::Point_3(points[i][0], points[i][1], points[i][2]), int(i)};
    box += input[i].first.bbox();
  }
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    // A lock grid of 50^3 cells over the points' box is CGAL's recommended setting.
    Delaunay::Lock_data_structure locks(box, 50);
    Delaunay dt(arena.max_concurrency() > 1 ? &locks : nullptr);
    dt.insert(input.begin(), input.end());
    if (dt.dimension() < 3) return;
    for (auto c : dt.all_cell_handles()) c->info() = -1;
    int index = 0;
    for (auto c : dt.finite_cell_handles()) c->info() = index++;
    mesh.tets.resize(index);
    mesh.neighbors.resize(index);
    for (auto c : dt.finite_cell_handles())
      for (int k = 0; k < 4; ++k) {
        mesh.tets[c->info()][k] = c->vertex(k)->info();
        mesh.neighbors[c->info()][k] = c->neighbor(k)->info();
      }
    canonicalize(mesh);
  });
  return mesh;
}

TriMesh delaunayTriangulate(const std::vector<std::array<double, 2>>& points) {
  TriMesh mesh;
  mesh.vertices = points;
  std::vector<std::pair<Kernel::Point_2, int>> input(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) input[i] = {Kernel::Point_2(points[i][0], points[i][1]), int(i)};
  Delaunay2 dt;
  dt.insert(input.begin(), input.end());
  if (dt.dimension() < 2) return mesh;
  for (auto f : dt.finite_face_handles())
    mesh.triangles.push_back({f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()});
  return mesh;
}

}  // namespace wellspaced
