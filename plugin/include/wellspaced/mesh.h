/// @file mesh.h
/// @brief Delaunay meshes of seed sets: the tetrahedralization (CGAL, confined to plugin/cgal/),
///        its restriction to a scene's domain with boundary faces labelled by CSG primitive, the
///        shape measures of a tetrahedron, and the mesh writers (.vtu, .msh, .mesh, .node).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "wellspaced/csg/csg_tree.h"

namespace wellspaced {

using Point3 = std::array<double, 3>;

/// A tetrahedral mesh on a set of points.
struct TetMesh {
  /// The input points, in input order (a repeated point stays a vertex but only one copy is
  /// meshed, so the others belong to no tet).
  std::vector<Point3> vertices;
  /// Positively oriented tets (det[v1 - v0, v2 - v0, v3 - v0] > 0), in a canonical order that
  /// depends on the points only (not on the thread count).
  std::vector<std::array<int, 4>> tets;
  /// neighbors[t][k]: the tet across the face of tets[t] opposite its vertex k; -1 when none.
  std::vector<std::array<int, 4>> neighbors;
  /// Set by restrictToDomain: the faces of kept tets with no kept tet on their other side,
  /// oriented outwards (right-hand normal out of the tet).
  std::vector<std::array<int, 3>> boundaryFaces;
  /// Per boundary face: the id (depth-first index) of the CSG primitive whose surface bounds the
  /// domain at the face (CsgDomain::decidingPrimitive at its centroid); -1 before restriction.
  std::vector<int> faceLabels;
};

/// @brief Delaunay tetrahedralization (CGAL's Delaunay_triangulation_3 with exact predicates and
/// spatial sorting; the TBB-parallel insertion when threads != 1). Unique for points in general
/// position; CGAL's symbolic perturbation decides degenerate (cospherical) cases.
/// @param points the vertices (fewer than 4 affinely independent points give no tets)
/// @param threads worker threads; 0: all cores, 1: sequential. The result never depends on it.
/// @return the mesh of the convex hull: vertices, tets and neighbors (no boundaryFaces)
TetMesh delaunayTetrahedralize(const std::vector<Point3>& points, int threads);

/// A triangulation of points in the plane.
struct TriMesh {
  std::vector<std::array<double, 2>> vertices;  ///< the input points, in input order
  std::vector<std::array<int, 3>> triangles;    ///< counter-clockwise
};

/// @brief Delaunay triangulation of points in the plane (CGAL's Delaunay_triangulation_2 with exact
/// predicates, sequential). @return the triangles of the convex hull; none for collinear points
TriMesh delaunayTriangulate(const std::vector<std::array<double, 2>>& points);

/// Which point of a tet decides whether it belongs to the domain.
enum class KeepRule {
  Circumcenter,  ///< the circumcenter (the tet's Delaunay ball is centred in the domain)
  Centroid       ///< the centroid (keeps more of the layer along the boundary, whose flat tets
                 ///< have their circumcenters outside)
};

/// @brief The tets of a mesh whose circumcenter (or centroid) lies in the domain (exact
/// membership), with the faces between kept and dropped (or missing) tets as boundaryFaces, each
/// labelled by the CSG primitive deciding the domain's boundary at the face's centroid.
/// @param mesh typically delaunayTetrahedralize's result (its neighbors are used)
/// @param domain the scene's domain
/// @param rule circumcenter or centroid
/// @return the kept tets in their order, neighbors renumbered (-1 across the boundary), all vertices
TetMesh restrictToDomain(const TetMesh& mesh, const CsgDomain<3>& domain, KeepRule rule);

/// @brief The mesh without the vertices that no tet uses (after restrictToDomain: a seed all of
/// whose Delaunay tets have their circumcenters outside; also repeated points): mesh files then
/// have no unconnected nodes, which meshers warn about (`gmsh -check`) or refuse.
/// @param mesh any mesh whose tets and boundaryFaces index its vertices
/// @param[out] kept optional: kept[i] is the index in `mesh` of the result's vertex i (increasing)
/// @return the used vertices in their order, tets and boundaryFaces renumbered; neighbors and
///         faceLabels unchanged
TetMesh withoutUnusedVertices(const TetMesh& mesh, std::vector<int>* kept = nullptr);

/// The circumscribed sphere of a tetrahedron.
struct Circumsphere {
  Point3 center;
  double radius;  ///< infinity for a flat tetrahedron
};

/// @brief Circumsphere of the tetrahedron abcd (double precision). @return radius infinity if flat
Circumsphere circumsphere(const Point3& a, const Point3& b, const Point3& c, const Point3& d);

/// Length of the shortest of the six edges of the tetrahedron abcd.
double shortestEdge(const Point3& a, const Point3& b, const Point3& c, const Point3& d);

/// The smallest of the six dihedral angles of the tetrahedron abcd, in degrees.
double minDihedralDegrees(const Point3& a, const Point3& b, const Point3& c, const Point3& d);

enum class MeshFormat {
  Vtu,    ///< VTK XML unstructured grid (ParaView), binary appended data
  Msh,    ///< Gmsh 4.1 ASCII
  Medit,  ///< Medit .mesh (ASCII)
  TetGen  ///< TetGen .node, .ele and .face beside each other
};

/// Format from the file name's extension (.vtu, .msh, .mesh, .node).
/// @throw InputError for other extensions (message names the file)
MeshFormat meshFormatFor(const std::string& path);

/// @brief Write the mesh: vertices, tets and the labelled boundary faces. Labels in the files are
/// primitive id + 1 (0 means "no label" in Gmsh, Medit and TetGen): the tets carry 0 where the
/// format has a volume label. Each file is written to a temporary name and renamed (a TetGen
/// mesh: all three files, renamed once all are written).
/// @param mesh the mesh; vertices are numbered from 1 in .msh, .mesh and .node files
/// @param path `X.vtu`, `X.msh`, `X.mesh`, or `X.node` (then also `X.ele`, `X.face`)
/// @throw InputError for an unknown extension or a file that cannot be written
void writeMesh(const TetMesh& mesh, const std::string& path);

}  // namespace wellspaced
