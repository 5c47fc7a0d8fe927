/// @file mesh_io.cpp
/// @brief Mesh writers: VTK XML .vtu (binary appended), Gmsh .msh 4.1 ASCII, Medit .mesh, and
///        TetGen .node/.ele/.face. Boundary-face labels are written as primitive id + 1.
#include <cstdint>
#include <map>

#include "files.h"
#include "wellspaced/errors.h"
#include "wellspaced/mesh.h"

namespace wellspaced {

namespace {

/// The file label of a boundary face: its primitive id + 1 (0 is "no label" in these formats).
int fileLabel(int primitive) { return primitive + 1; }

/// The same path with another extension (for the TetGen files beside X.node).
std::string withExtension(const std::string& path, const std::string& ext) {
  return path.substr(0, path.size() - extensionOf(path).size()) + ext;
}

constexpr std::uint8_t kVtkTriangle = 5, kVtkTetra = 10;

static_assert(sizeof(Point3) == 24 && sizeof(std::array<int, 4>) == 16 && sizeof(std::array<int, 3>) == 12,
              "the .vtu writer copies these arrays as they are");

void writeVtu(const TetMesh& mesh, const std::string& path) {
  const std::uint16_t probe = 1;
  const bool little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
  const std::size_t tets = mesh.tets.size(), faces = mesh.boundaryFaces.size(), cells = tets + faces;
  // Appended arrays, each preceded by its byte count (UInt64 headers).
  const std::uint64_t pointBytes = 24 * mesh.vertices.size(), connectivityBytes = 4 * (4 * tets + 3 * faces),
                      offsetBytes = 8 * cells, typeBytes = cells, labelBytes = 4 * cells;
  std::uint64_t offset = 0;
  auto next = [&](std::uint64_t bytes) {
    const std::uint64_t at = offset;
    offset += 8 + bytes;
    return at;
  };
  AtomicFile f(path);
  f.print(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n"
      "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n",
      little ? "LittleEndian" : "BigEndian", mesh.vertices.size(), cells);
  f.print(
      "      <Points>\n"
      "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" "
      "offset=\"{}\"/>\n"
      "      </Points>\n",
      next(pointBytes));
  f.print(
      "      <Cells>\n"
      "        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\n",
      next(connectivityBytes));
  f.print("        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\n",
          next(offsetBytes));
  f.print(
      "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/>\n"
      "      </Cells>\n",
      next(typeBytes));
  f.print(
      "      <CellData Scalars=\"label\">\n"
      "        <DataArray type=\"Int32\" Name=\"label\" format=\"appended\" offset=\"{}\"/>\n"
      "      </CellData>\n"
      "    </Piece>\n"
      "  </UnstructuredGrid>\n"
      "  <AppendedData encoding=\"raw\">\n   _",
      next(labelBytes));
  auto header = [&](std::uint64_t bytes) { f.write(&bytes, 8); };
  header(pointBytes);
  f.write(mesh.vertices.data(), pointBytes);
  header(connectivityBytes);
  f.write(mesh.tets.data(), 16 * tets);
  f.write(mesh.boundaryFaces.data(), 12 * faces);
  std::vector<std::int64_t> offsets(cells);
  for (std::size_t c = 0; c < cells; ++c) offsets[c] = (c ? offsets[c - 1] : 0) + (c < tets ? 4 : 3);
  header(offsetBytes);
  f.write(offsets.data(), offsetBytes);
  std::vector<std::uint8_t> types(cells, kVtkTriangle);
  std::fill(types.begin(), types.begin() + tets, kVtkTetra);
  header(typeBytes);
  f.write(types.data(), typeBytes);
  std::vector<std::int32_t> labels(tets, 0);
  for (int l : mesh.faceLabels) labels.push_back(fileLabel(l));
  header(labelBytes);
  f.write(labels.data(), labelBytes);
  f.print("\n  </AppendedData>\n</VTKFile>\n");
  f.commit();
}

/// Gmsh 4.1: one volume entity (physical volume 1, "domain") holding every node and tet, and one
/// surface entity per label (physical surface = label) holding its boundary triangles.
void writeMsh(const TetMesh& mesh, const std::string& path) {
  std::map<int, std::vector<std::size_t>> facesOf;  // file label -> faces
  for (std::size_t i = 0; i < mesh.boundaryFaces.size(); ++i) facesOf[fileLabel(mesh.faceLabels[i])].push_back(i);
  AABB<3> box;
  for (const auto& p : mesh.vertices) box.extend(Vec<3>{p});
  if (mesh.vertices.empty()) box = {Vec<3>{}, Vec<3>{}};
  const std::string bbox = fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}", box.lo[0], box.lo[1],
                                       box.lo[2], box.hi[0], box.hi[1], box.hi[2]);
  AtomicFile f(path);
  f.print("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n{}\n", facesOf.size() + 1);
  for (const auto& [label, faces] : facesOf) f.print("2 {} \"primitive {}\"\n", label, label - 1);
  f.print("3 1 \"domain\"\n$EndPhysicalNames\n$Entities\n0 0 {} 1\n", facesOf.size());
  for (const auto& [label, faces] : facesOf) f.print("{} {} 1 {} 0\n", label, bbox, label);
  f.print("1 {} 1 1 {}", bbox, facesOf.size());
  for (const auto& [label, faces] : facesOf) f.print(" {}", label);
  const std::size_t n = mesh.vertices.size();
  f.print("\n$EndEntities\n$Nodes\n1 {} 1 {}\n3 1 0 {}\n", n, n, n);
  for (std::size_t i = 1; i <= n; ++i) f.print("{}\n", i);
  for (const auto& p : mesh.vertices) f.print("{:.17g} {:.17g} {:.17g}\n", p[0], p[1], p[2]);
  const std::size_t elements = mesh.tets.size() + mesh.boundaryFaces.size();
  f.print("$EndNodes\n$Elements\n{} {} 1 {}\n3 1 4 {}\n", facesOf.size() + 1, elements, elements, mesh.tets.size());
  std::size_t tag = 0;
  for (const auto& t : mesh.tets) f.print("{} {} {} {} {}\n", ++tag, t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1);
  for (const auto& [label, faces] : facesOf) {
    f.print("2 {} 2 {}\n", label, faces.size());
    for (std::size_t i : faces) {
      const auto& v = mesh.boundaryFaces[i];
      f.print("{} {} {} {}\n", ++tag, v[0] + 1, v[1] + 1, v[2] + 1);
    }
  }
  f.print("$EndElements\n");
  f.commit();
}

void writeMedit(const TetMesh& mesh, const std::string& path) {
  AtomicFile f(path);
  f.print("MeshVersionFormatted 2\nDimension 3\nVertices\n{}\n", mesh.vertices.size());
  for (const auto& p : mesh.vertices) f.print("{:.17g} {:.17g} {:.17g} 0\n", p[0], p[1], p[2]);
  f.print("Tetrahedra\n{}\n", mesh.tets.size());
  for (const auto& t : mesh.tets) f.print("{} {} {} {} 0\n", t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1);
  f.print("Triangles\n{}\n", mesh.boundaryFaces.size());
  for (std::size_t i = 0; i < mesh.boundaryFaces.size(); ++i) {
    const auto& v = mesh.boundaryFaces[i];
    f.print("{} {} {} {}\n", v[0] + 1, v[1] + 1, v[2] + 1, fileLabel(mesh.faceLabels[i]));
  }
  f.print("End\n");
  f.commit();
}

/// TetGen: X.node, X.ele and X.face, numbered from 1; each face carries its label as boundary
/// marker. All three are renamed into place only once all three are written.
void writeTetGen(const TetMesh& mesh, const std::string& path) {
  AtomicFile node(path), ele(withExtension(path, "ele")), face(withExtension(path, "face"));
  node.print("{} 3 0 0\n", mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& p = mesh.vertices[i];
    node.print("{} {:.17g} {:.17g} {:.17g}\n", i + 1, p[0], p[1], p[2]);
  }
  ele.print("{} 4 0\n", mesh.tets.size());
  for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
    const auto& t = mesh.tets[i];
    ele.print("{} {} {} {} {}\n", i + 1, t[0] + 1, t[1] + 1, t[2] + 1, t[3] + 1);
  }
  face.print("{} 1\n", mesh.boundaryFaces.size());
  for (std::size_t i = 0; i < mesh.boundaryFaces.size(); ++i) {
    const auto& v = mesh.boundaryFaces[i];
    face.print("{} {} {} {} {}\n", i + 1, v[0] + 1, v[1] + 1, v[2] + 1, fileLabel(mesh.faceLabels[i]));
  }
  for (AtomicFile* file : {&node, &ele, &face}) file->close();
  for (AtomicFile* file : {&node, &ele, &face}) file->rename();
}

}  // namespace

MeshFormat meshFormatFor(const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext == "vtu") return MeshFormat::Vtu;
  if (ext == "msh") return MeshFormat::Msh;
  if (ext == "mesh") return MeshFormat::Medit;
  if (ext == "node") return MeshFormat::TetGen;
  throw InputError(path + ": expected a mesh name ending in .vtu, .msh, .mesh or .node, got \"." + ext + "\"");
}

void writeMesh(const TetMesh& mesh, const std::string& path) {
  switch (meshFormatFor(path)) {
    case MeshFormat::Vtu:
      return writeVtu(mesh, path);
    case MeshFormat::Msh:
      return writeMsh(mesh, path);
    case MeshFormat::Medit:
      return writeMedit(mesh, path);
    case MeshFormat::TetGen:
      return writeTetGen(mesh, path);
  }
}

}  // namespace wellspaced
