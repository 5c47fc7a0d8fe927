// Meshes: the Delaunay tetrahedralization checked by brute force (empty circumspheres, volume of
// the hull), the restriction to the domain against independently computed circumcenters and
// centroids, the boundary faces as a closed outward surface labelled by primitive, every writer
// read back by readers the project did not write (meshio, gmsh, tetgen), and the seed reader on
// PLY and xyz files of every kind.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "temp_dir.h"
#include "tet_oracle.h"
#include "wellspaced/errors.h"
#include "wellspaced/mesh.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {
namespace {

namespace fs = std::filesystem;
using test::P3;

std::vector<Point3> randomPoints(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Point3> p(n);
  for (auto& x : p) x = {u(rng), u(rng), u(rng)};
  return p;
}

std::array<P3, 4> corners(const TetMesh& m, const std::array<int, 4>& t) {
  return {m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]], m.vertices[t[3]]};
}


/// A fresh directory per test, removed afterwards.
class Files : public test::TempDirTest {
 protected:
  /// Run a shell command in the directory; its exit status, output in `output`.
  int shell(const std::string& command, std::string& output) {
    const fs::path out = dir_ / "shell-output.txt";
    const int status = std::system(("cd " + dir_.string() + " && " + command + " > " + out.string() + " 2>&1").c_str());
    output = test::readFile(out);
    fs::remove(out);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
};

// ---------------------------------------------------------------------------------------------
// Delaunay

TEST(Delaunay, EmptyCircumspheresPositiveTetsFillingTheHull) {
  std::vector<Point3> pts = randomPoints(300, 1);
  for (int c = 0; c < 8; ++c) pts.push_back({double(c & 1), double(c >> 1 & 1), double(c >> 2 & 1)});  // hull: the cube
  const TetMesh dt = delaunayTetrahedralize(pts, 1);
  ASSERT_GT(dt.tets.size(), 1000u);
  EXPECT_EQ(dt.vertices, pts);
  double volume = 0;
  for (std::size_t t = 0; t < dt.tets.size(); ++t) {
    const auto c = corners(dt, dt.tets[t]);
    const double v6 = test::orientedVolume6(c[0], c[1], c[2], c[3]);
    ASSERT_GT(v6, 0) << "tet " << t << " not positively oriented";
    volume += v6 / 6;
    const P3 o = test::circumcenterByCramer(c[0], c[1], c[2], c[3]);
    const double r = test::dist(o, c[0]);
    for (std::size_t i = 0; i < pts.size(); ++i)
      ASSERT_GE(test::dist(o, pts[i]), r * (1 - 1e-9)) << "point " << i << " inside the circumsphere of tet " << t;
    for (int k = 0; k < 4; ++k) {
      const int nb = dt.neighbors[t][k];
      if (nb < 0) continue;
      // The neighbour across the face opposite vertex k holds the other three vertices and points back.
      int shared = 0;
      for (int v : dt.tets[nb]) shared += std::count(dt.tets[t].begin(), dt.tets[t].end(), v);
      EXPECT_EQ(shared, 3);
      EXPECT_EQ(std::count(dt.tets[nb].begin(), dt.tets[nb].end(), dt.tets[t][k]), 0);
      EXPECT_EQ(std::count(dt.neighbors[nb].begin(), dt.neighbors[nb].end(), int(t)), 1);
    }
  }
  EXPECT_NEAR(volume, 1.0, 1e-9);
}

TEST(Delaunay, SameTetsForAnyThreadCountAndRepeatedPointsAreMeshedOnce) {
  std::vector<Point3> pts = randomPoints(20000, 2);
  pts.push_back(pts[7]);  // a repeated point
  const TetMesh one = delaunayTetrahedralize(pts, 1), two = delaunayTetrahedralize(pts, 2);
  EXPECT_EQ(one.tets, two.tets);
  EXPECT_EQ(one.neighbors, two.neighbors);
  std::vector<int> used(pts.size(), 0);
  for (const auto& t : one.tets)
    for (int v : t) used[v] = 1;
  EXPECT_EQ(used[7] + used[pts.size() - 1], 1);
  EXPECT_EQ(std::count(used.begin(), used.end(), 1), std::ptrdiff_t(pts.size() - 1));
}

TEST(Delaunay, TooFewOrFlatPointsGiveNoTets) {
  EXPECT_TRUE(delaunayTetrahedralize({}, 1).tets.empty());
  EXPECT_TRUE(delaunayTetrahedralize({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.2, 0}}, 1).tets.empty());
}

TEST(Delaunay, PlanarTrianglesAreCounterClockwiseWithEmptyCircumcircles) {
  std::vector<std::array<double, 2>> pts;
  for (const auto& p : randomPoints(300, 5)) pts.push_back({p[0], p[1]});
  for (int c = 0; c < 4; ++c) pts.push_back({double(c & 1), double(c >> 1)});  // hull: the square
  const TriMesh dt = delaunayTriangulate(pts);
  ASSERT_GT(dt.triangles.size(), 500u);
  double area = 0;
  for (const auto& t : dt.triangles) {
    const P3 a{pts[t[0]][0], pts[t[0]][1], 0}, b{pts[t[1]][0], pts[t[1]][1], 0}, c{pts[t[2]][0], pts[t[2]][1], 0};
    const double twice = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    ASSERT_GT(twice, 0);
    area += twice / 2;
    // The circumcenter: where the perpendicular bisectors of ab and ac meet (Cramer's rule).
    const double bx = b[0] - a[0], by = b[1] - a[1], cx = c[0] - a[0], cy = c[1] - a[1];
    const double d = 2 * (bx * cy - by * cx);
    const P3 o{a[0] + (cy * (bx * bx + by * by) - by * (cx * cx + cy * cy)) / d,
               a[1] + (bx * (cx * cx + cy * cy) - cx * (bx * bx + by * by)) / d, 0};
    const double r = test::dist(o, a);
    for (const auto& q : pts) ASSERT_GE(test::dist(o, {q[0], q[1], 0}), r * (1 - 1e-9));
  }
  EXPECT_NEAR(area, 1.0, 1e-9);
  EXPECT_TRUE(delaunayTriangulate({{0, 0}, {1, 1}, {2, 2}}).triangles.empty());
}

// ---------------------------------------------------------------------------------------------
// Restriction

/// A box with a spherical hole breaking through its top face: primitives 0 (box), 1 (sphere);
/// interior seeds only (the restriction tests measure the layer the rules leave along the boundary).
Scene boxWithHole(double h) {
  return parseScene(R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,0.6]}},
                                     {"sphere": {"center": [0.5,0.5,0.6], "radius": 0.3}}]},
                        "spacing": {"constant": )" +
                        std::to_string(h) + R"(}, "generator": {"conform": false}})",
                    "hole.json");
}

TEST(Restriction, KeepsExactlyTheTetsWhoseCircumcenterOrCentroidIsInside) {
  Scene scene = boxWithHole(0.08);
  const CsgDomain<3>& domain = *scene.geometry3.domain;
  const TetMesh dt = delaunayTetrahedralize(generate(scene, {}).points, 1);
  for (KeepRule rule : {KeepRule::Circumcenter, KeepRule::Centroid}) {
    const TetMesh kept = restrictToDomain(dt, domain, rule);
    std::vector<std::array<int, 4>> expected;
    for (const auto& t : dt.tets) {
      const auto c = corners(dt, t);
      P3 at = test::circumcenterByCramer(c[0], c[1], c[2], c[3]);
      if (rule == KeepRule::Centroid)
        for (int k = 0; k < 3; ++k) at[k] = (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4;
      if (domain.contains(Vec<3>{at})) expected.push_back(t);
    }
    EXPECT_EQ(kept.tets, expected) << (rule == KeepRule::Centroid ? "centroid" : "circumcenter");
    EXPECT_LT(kept.tets.size(), dt.tets.size());
    // The kept tets fill the domain but for a layer along the boundary thinner than the spacing
    // (no seeds lie on the boundary yet), and stay near it: no centroid farther out than h / 2.
    double volume = 0, farthestOut = -1;
    for (const auto& t : kept.tets) {
      const auto c = corners(kept, t);
      volume += test::orientedVolume6(c[0], c[1], c[2], c[3]) / 6;
      Vec<3> centroid;
      for (int k = 0; k < 3; ++k) centroid[k] = (c[0][k] + c[1][k] + c[2][k] + c[3][k]) / 4;
      farthestOut = std::max(farthestOut, domain.signedBound(centroid));
    }
    const double exact = 0.6 - 2 * M_PI / 3 * 0.027, boundaryArea = 4.4 - M_PI * 0.09 + 2 * M_PI * 0.09;
    EXPECT_LT(volume, exact);
    EXPECT_GT(volume, exact - boundaryArea * 0.08 / 2);
    EXPECT_LT(farthestOut, 0.04);
    std::printf("%s rule: %zu of %zu tets, volume %.4f of %.4f, farthest centroid out %.4f\n",
                rule == KeepRule::Centroid ? "centroid" : "circumcenter", kept.tets.size(), dt.tets.size(), volume,
                exact, farthestOut);
  }
}

TEST(Restriction, BoundaryIsAClosedOutwardSurfaceLabelledByPrimitive) {
  Scene scene = boxWithHole(0.06);
  const CsgDomain<3>& domain = *scene.geometry3.domain;
  const TetMesh dt = delaunayTetrahedralize(generate(scene, {}).points, 1);
  const TetMesh m = restrictToDomain(dt, domain, KeepRule::Circumcenter);
  ASSERT_EQ(m.faceLabels.size(), m.boundaryFaces.size());
  // Each face belongs to exactly one kept tet, whose fourth vertex lies behind it.
  std::map<std::array<int, 3>, std::vector<int>> tetsOfFace;
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int k = 0; k < 4; ++k) {
      std::array<int, 3> f;
      for (int i = 0, n = 0; i < 4; ++i)
        if (i != k) f[n++] = m.tets[t][i];
      std::sort(f.begin(), f.end());
      tetsOfFace[f].push_back(int(t));
    }
  std::map<std::pair<int, int>, int> directedEdges;
  std::size_t boxFaces = 0, sphereFaces = 0;
  for (std::size_t i = 0; i < m.boundaryFaces.size(); ++i) {
    const auto& f = m.boundaryFaces[i];
    std::array<int, 3> key = f;
    std::sort(key.begin(), key.end());
    ASSERT_EQ(tetsOfFace[key].size(), 1u) << "boundary face " << i;
    const auto& tet = m.tets[tetsOfFace[key][0]];
    const int opposite = tet[0] + tet[1] + tet[2] + tet[3] - f[0] - f[1] - f[2];
    EXPECT_LT(test::orientedVolume6(m.vertices[f[0]], m.vertices[f[1]], m.vertices[f[2]], m.vertices[opposite]), 0)
        << "face " << i << " does not face outwards";
    for (int k = 0; k < 3; ++k) ++directedEdges[{f[k], f[(k + 1) % 3]}];
    // The label is the primitive whose surface is clearly the nearest to the face's centroid.
    Vec<3> c;
    for (int v : f)
      for (int k = 0; k < 3; ++k) c[k] += m.vertices[v][k] / 3;
    const double toBox = std::abs(primitiveSignedDistance(*domain.primitives()[0], c));
    const double toSphere = std::abs(primitiveSignedDistance(*domain.primitives()[1], c));
    if (std::abs(toBox - toSphere) < 0.06) continue;
    EXPECT_EQ(m.faceLabels[i], toBox < toSphere ? 0 : 1) << "face " << i;
    (toBox < toSphere ? boxFaces : sphereFaces)++;
  }
  EXPECT_GT(boxFaces, 100u);
  EXPECT_GT(sphereFaces, 50u);
  // The boundary of a union of oriented tets is a closed oriented surface: each edge is used as
  // often in one direction as in the other (more than once where the union is pinched).
  for (const auto& [edge, count] : directedEdges) {
    const auto reverse = directedEdges.find({edge.second, edge.first});
    ASSERT_NE(reverse, directedEdges.end());
    EXPECT_EQ(count, reverse->second);
  }
  // Kept tets' neighbours across boundary faces are -1, and only there.
  std::size_t missing = 0;
  for (const auto& nb : m.neighbors) missing += std::count(nb.begin(), nb.end(), -1);
  EXPECT_EQ(missing, m.boundaryFaces.size());
}

// With boundary seeds some seed can have all its Delaunay tets' circumcenters outside; the mesh
// files then carry only the vertices that tets use, renumbered in order.
TEST(Restriction, UnusedVerticesAreLeftOutAndTheRestRenumbered) {
  Scene scene = parseScene(R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,0.6]}},
                                 {"sphere": {"center": [0.5,0.5,0.6], "radius": 0.3}}]},
                               "spacing": {"constant": 0.08}})",
                           "hole.json");
  const TetMesh m = restrictToDomain(delaunayTetrahedralize(generate(scene, {}).points, 1),
                                     *scene.geometry3.domain, KeepRule::Circumcenter);
  std::vector<char> used(m.vertices.size());
  for (const auto& t : m.tets)
    for (int v : t) used[v] = 1;
  std::vector<int> kept;
  const TetMesh c = withoutUnusedVertices(m, &kept);
  ASSERT_EQ(c.vertices.size(), std::size_t(std::count(used.begin(), used.end(), 1)));
  ASSERT_EQ(kept.size(), c.vertices.size());
  EXPECT_TRUE(std::is_sorted(kept.begin(), kept.end()));
  for (std::size_t i = 0; i < kept.size(); ++i) {
    EXPECT_TRUE(used[kept[i]]);
    EXPECT_EQ(c.vertices[i], m.vertices[kept[i]]);
  }
  ASSERT_EQ(c.tets.size(), m.tets.size());
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (int k = 0; k < 4; ++k) EXPECT_EQ(kept[c.tets[t][k]], m.tets[t][k]);
  ASSERT_EQ(c.boundaryFaces.size(), m.boundaryFaces.size());
  for (std::size_t f = 0; f < m.boundaryFaces.size(); ++f)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(kept[c.boundaryFaces[f][k]], m.boundaryFaces[f][k]);
  EXPECT_EQ(c.neighbors, m.neighbors);
  EXPECT_EQ(c.faceLabels, m.faceLabels);
  // A hand-made mesh: vertex 1 is in no tet.
  TetMesh h;
  h.vertices = {{0, 0, 0}, {9, 9, 9}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  h.tets = {{0, 2, 3, 4}};
  h.neighbors = {{-1, -1, -1, -1}};
  const TetMesh hc = withoutUnusedVertices(h);
  ASSERT_EQ(hc.vertices.size(), 4u);
  EXPECT_EQ(hc.tets[0], (std::array<int, 4>{0, 1, 2, 3}));
  EXPECT_EQ(hc.vertices[1], (Point3{1, 0, 0}));
}

TEST(TetShape, MeasuresOfKnownTets) {
  // The regular tet: radius-edge sqrt(6)/4, dihedral acos(1/3).
  const Point3 a{1, 1, 1}, b{1, -1, -1}, c{-1, 1, -1}, d{-1, -1, 1};
  const Circumsphere s = circumsphere(a, b, c, d);
  EXPECT_NEAR(s.radius, std::sqrt(3.0), 1e-12);
  for (double x : s.center) EXPECT_NEAR(x, 0, 1e-12);
  EXPECT_NEAR(s.radius / shortestEdge(a, b, c, d), std::sqrt(6.0) / 4, 1e-12);
  EXPECT_NEAR(minDihedralDegrees(a, b, c, d), std::acos(1.0 / 3) * 180 / M_PI, 1e-9);
  // The corner tet: right dihedral angles at the corner, acos(1/sqrt(3)) at the far face.
  EXPECT_NEAR(minDihedralDegrees({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}),
              std::acos(1 / std::sqrt(3.0)) * 180 / M_PI, 1e-9);
  EXPECT_TRUE(std::isinf(circumsphere({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}).radius));
  // Against the independent formulas on random tets.
  const std::vector<Point3> p = randomPoints(400, 3);
  for (std::size_t i = 0; i < p.size(); i += 4) {
    const std::array<P3, 4> t{p[i], p[i + 1], p[i + 2], p[i + 3]};
    const P3 o = test::circumcenterByCramer(t[0], t[1], t[2], t[3]);
    const Circumsphere cs = circumsphere(t[0], t[1], t[2], t[3]);
    EXPECT_NEAR(cs.radius, test::dist(o, t[0]), 1e-8 * cs.radius);
    EXPECT_NEAR(minDihedralDegrees(t[0], t[1], t[2], t[3]), test::smallestDihedral(t), 1e-7);
    EXPECT_DOUBLE_EQ(shortestEdge(t[0], t[1], t[2], t[3]), test::smallestEdge(t));
  }
}

// ---------------------------------------------------------------------------------------------
// Writers, read back by others

class Writers : public Files {
 protected:
  void SetUp() override {
    Files::SetUp();
    Scene scene = boxWithHole(0.1);
    mesh_ = withoutUnusedVertices(restrictToDomain(delaunayTetrahedralize(generate(scene, {}).points, 1),
                                                   *scene.geometry3.domain, KeepRule::Circumcenter));
    ASSERT_GT(mesh_.tets.size(), 300u);
  }
  TetMesh mesh_;
};

/// Prints what meshio read: the counts, the points, the tets, then "a b c label" per triangle.
const char* kMeshioDump = R"(import sys, meshio, numpy
m = meshio.read(sys.argv[1])
label = {"vtu": "label", "msh": "gmsh:physical", "mesh": "medit:ref"}.get(sys.argv[2])
tets, faces = [], []
for i, block in enumerate(m.cells):
    labels = m.cell_data[label][i] if label else numpy.zeros(len(block.data))
    for cell, l in zip(block.data, labels):
        if block.type == "tetra": tets.append(cell)
        elif block.type == "triangle": faces.append((*cell, l))
        else: raise SystemExit("unexpected cell type " + block.type)
print(len(m.points), len(tets), len(faces))
for p in m.points: print(*(repr(float(x)) for x in p))
for t in tets: print(*t)
for f in faces: print(*(int(x) for x in f))
)";

TEST_F(Writers, EveryFormatIsReadBackByMeshio) {
  const char* python = "/usr/bin/python3";
  std::string out;
  if (shell(std::string(python) + " -c 'import meshio'", out) != 0)
    GTEST_SKIP() << "Debian's python3-meshio is not installed";
  std::ofstream(dir_ / "dump.py") << kMeshioDump;
  std::vector<std::array<int, 4>> wantFaces;  // a b c label (primitive id + 1 in the files)
  for (std::size_t i = 0; i < mesh_.boundaryFaces.size(); ++i) {
    const auto& f = mesh_.boundaryFaces[i];
    wantFaces.push_back({f[0], f[1], f[2], mesh_.faceLabels[i] + 1});
  }
  std::sort(wantFaces.begin(), wantFaces.end());
  for (const char* ext : {"vtu", "msh", "mesh", "node"}) {
    SCOPED_TRACE(ext);
    const std::string file = std::string("m.") + ext;
    writeMesh(mesh_, (dir_ / file).string());
    ASSERT_EQ(shell(std::string(python) + " dump.py " + file + " " + ext, out), 0) << out;
    std::istringstream in(out);
    std::size_t points = 0, tets = 0, faces = 0;
    in >> points >> tets >> faces;
    ASSERT_EQ(points, mesh_.vertices.size());
    ASSERT_EQ(tets, mesh_.tets.size());
    for (const auto& p : mesh_.vertices) {
      Point3 q;
      in >> q[0] >> q[1] >> q[2];
      ASSERT_EQ(q, p);  // Python's repr round-trips doubles exactly
    }
    for (const auto& t : mesh_.tets) {
      std::array<int, 4> u;
      in >> u[0] >> u[1] >> u[2] >> u[3];
      ASSERT_EQ(u, t);
    }
    std::vector<std::array<int, 4>> gotFaces(faces);
    for (auto& f : gotFaces) in >> f[0] >> f[1] >> f[2] >> f[3];
    ASSERT_FALSE(in.fail());
    std::sort(gotFaces.begin(), gotFaces.end());  // Gmsh groups the faces by label
    if (std::string(ext) != "node") {
      EXPECT_EQ(gotFaces, wantFaces);  // meshio reads only the .node and .ele of TetGen files
    }
  }
  EXPECT_TRUE(fs::exists(dir_ / "m.ele"));
  EXPECT_TRUE(fs::exists(dir_ / "m.face"));
}

TEST_F(Writers, GmshChecksTheMsh) {
  std::string out;
  if (shell("command -v gmsh", out) != 0) GTEST_SKIP() << "gmsh is not installed";
  writeMesh(mesh_, (dir_ / "m.msh").string());
  ASSERT_EQ(shell("gmsh -check m.msh", out), 0) << out;
  EXPECT_NE(out.find(std::to_string(mesh_.vertices.size()) + " nodes"), std::string::npos) << out;
  EXPECT_NE(out.find(std::to_string(mesh_.tets.size() + mesh_.boundaryFaces.size()) + " elements"), std::string::npos)
      << out;
  EXPECT_EQ(out.find("Error"), std::string::npos) << out;
  EXPECT_EQ(out.find("Warning"), std::string::npos) << out;
}

TEST_F(Writers, TetGenReadsTheNodeEleAndFaceFiles) {
  std::string out;
  if (shell("command -v tetgen", out) != 0) GTEST_SKIP() << "tetgen is not installed";
  writeMesh(mesh_, (dir_ / "m.node").string());
  // -r: read the mesh; -C: check its consistency; -V: statistics.
  ASSERT_EQ(shell("tetgen -rCV m", out), 0) << out;
  EXPECT_NE(out.find("the mesh appears to be consistent"), std::string::npos) << out;
  EXPECT_NE(out.find("Mesh boundaries connected correctly"), std::string::npos) << out;
  EXPECT_NE(out.find("Mesh tetrahedra: " + std::to_string(mesh_.tets.size())), std::string::npos) << out;
  EXPECT_NE(out.find("Mesh faces on facets: " + std::to_string(mesh_.boundaryFaces.size())), std::string::npos) << out;
  // TetGen's own smallest dihedral angle agrees with ours.
  double smallest = 180;
  for (const auto& t : mesh_.tets) {
    const auto c = corners(mesh_, t);
    smallest = std::min(smallest, minDihedralDegrees(c[0], c[1], c[2], c[3]));
  }
  const auto at = out.find("Smallest dihedral:");
  ASSERT_NE(at, std::string::npos) << out;
  EXPECT_NEAR(std::stod(out.substr(at + std::strlen("Smallest dihedral:"))), smallest, 1e-3);
}

TEST_F(Writers, UnknownExtensionAndUnwritableFolder) {
  try {
    writeMesh(mesh_, (dir_ / "m.stl").string());
    ADD_FAILURE() << "accepted .stl";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir_ / "m.stl").string() + ": expected a mesh name ending in .vtu, .msh, .mesh or .node, got \".stl\"");
  }
  EXPECT_THROW(writeMesh(mesh_, (dir_ / "no/such/m.vtu").string()), InputError);
  EXPECT_TRUE(fs::is_empty(dir_));
}

// ---------------------------------------------------------------------------------------------
// Seed reader

class SeedFiles : public Files {
 protected:
  fs::path write(const std::string& name, const std::string& bytes) {
    std::ofstream(dir_ / name, std::ios::binary) << bytes;
    return dir_ / name;
  }
  template <class T>
  static std::string bytesOf(T value, bool bigEndian) {
    std::string b(sizeof(T), '\0');
    std::memcpy(b.data(), &value, sizeof(T));
    if (bigEndian) std::reverse(b.begin(), b.end());
    return b;
  }
  std::string expectError(const fs::path& p) {
    try {
      readSeeds(p.string());
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << p << " was accepted";
    return "";
  }
};

TEST_F(SeedFiles, WrittenSeedsReadBackExactly) {
  SeedSet s;
  s.points = randomPoints(1000, 4);
  for (const auto& p : s.points) s.spacing.push_back(p[0] + 1);
  for (const char* name : {"s.ply", "s.xyz"}) {
    writeSeeds(s, (dir_ / name).string());
    const SeedSet r = readSeeds((dir_ / name).string());
    EXPECT_EQ(r.points, s.points) << name;
    if (std::string(name) == "s.ply") {
      EXPECT_EQ(r.spacing, s.spacing);
    }
  }
}

TEST_F(SeedFiles, PlyOfAnyEncodingTypesAndElementOrder) {
  const std::vector<Point3> want = {{0.5, -1.25, 3}, {1e-3, 2, -7.5}};
  // ASCII, an element before the vertices, a list property, int and float types, CRLF lines.
  const fs::path ascii = write("a.ply",
                               "ply\r\nformat ascii 1.0\r\ncomment by hand\r\nelement face 1\r\n"
                               "property list uchar int vertex_indices\r\nelement vertex 2\r\nproperty int id\r\n"
                               "property float x\r\nproperty double y\r\nproperty double z\r\nend_header\r\n"
                               "3 0 1 1\r\n7 0.5 -1.25 3\r\n8 0.001 2 -7.5\r\n");
  const SeedSet a = readSeeds(ascii.string());
  ASSERT_EQ(a.points.size(), 2u);
  EXPECT_EQ(a.points[0][0], 0.5);
  EXPECT_EQ(a.points[1][0], double(0.001f));  // stored as float
  EXPECT_EQ(a.points[1][1], 2);
  EXPECT_EQ(a.points[1][2], -7.5);
  EXPECT_TRUE(a.spacing.empty());
  // Binary of both byte orders: float x, y, z with a uchar colour, and a trailing face element.
  for (bool big : {false, true}) {
    std::string body;
    for (const auto& p : want) {
      for (double c : p) body += bytesOf(float(c), big);
      body += bytesOf<unsigned char>(200, big);
    }
    body += bytesOf<unsigned char>(3, big) + bytesOf<int>(0, big) + bytesOf<int>(1, big) + bytesOf<int>(0, big);
    const fs::path bin =
        write(big ? "be.ply" : "le.ply",
              std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 2\nproperty float32 x\nproperty float32 y\nproperty float32 z\n"
                  "property uchar red\nelement face 1\nproperty list uint8 int32 vertex_indices\n"
                  "end_header\n" +
                  body);
    const SeedSet b = readSeeds(bin.string());
    ASSERT_EQ(b.points.size(), 2u);
    for (int i = 0; i < 2; ++i)
      for (int k = 0; k < 3; ++k) EXPECT_EQ(b.points[i][k], double(float(want[i][k]))) << (big ? "big" : "little");
  }
}

TEST_F(SeedFiles, XyzSkipsCommentsAndExtraColumns) {
  const SeedSet s = readSeeds(write("s.xyz", "# x y z nx ny nz\n\n1 2 3 0 0 1\n  -4.5e-1\t5 +6\n").string());
  EXPECT_EQ(s.points, (std::vector<Point3>{{1, 2, 3}, {-0.45, 5, 6}}));
}

TEST_F(SeedFiles, BrokenFilesAreNamedWithWhatWasExpected) {
  const std::string d = dir_.string() + "/";
  EXPECT_EQ(expectError(write("n.ply",
                              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float a\nproperty float b\n"
                              "end_header\n1 2\n")),
            d + "n.ply: expected a PLY vertex element with x, y, z properties, got element vertex with a, b");
  EXPECT_EQ(expectError(write("f.ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n")),
            d + "f.ply: expected a PLY vertex element with x, y, z properties, got element face with no properties");
  EXPECT_EQ(expectError(write("t.ply",
                              "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\n"
                              "property double y\nproperty double z\nend_header\n" +
                                  std::string(30, '\0'))),
            d + "t.ply: the PLY data ends early (vertex 1)");
  EXPECT_EQ(expectError(write("e.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n")),
            d + "e.ply:2: expected a PLY format ascii, binary_little_endian or binary_big_endian, got "
                "\"binary_middle_endian\"");
  EXPECT_EQ(expectError(write("h.ply", "ply\nformat ascii 1.0\nelement vertex 1\n")),
            d + "h.ply: expected \"end_header\" in the PLY header, got the end of the file");
  EXPECT_EQ(expectError(write("nan.ply",
                              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                              "property float z\nend_header\n1 nan 2\n")),
            d + "nan.ply: vertex 0: expected finite coordinates, got nan");
  EXPECT_EQ(expectError(write("x.ply", "solid stl\n")),
            d + "x.ply: expected a PLY file starting with \"ply\", got \"solid stl\"");
  EXPECT_EQ(expectError(write("b.xyz", "1 2 3\n4 five 6\n")),
            d + "b.xyz:2: expected three finite numbers x y z, got \"4 five 6\"");
  EXPECT_EQ(expectError(write("s.xyz", "1 2\n")), d + "s.xyz:1: expected three finite numbers x y z, got \"1 2\"");
  EXPECT_EQ(expectError(dir_ / "none.ply"), d + "none.ply: cannot read the file (No such file or directory)");
  EXPECT_EQ(expectError(write("s.csv", "1,2,3\n")),
            d + "s.csv: expected a seed file ending in .xyz or .ply, got \".csv\"");
}

}  // namespace
}  // namespace wellspaced
