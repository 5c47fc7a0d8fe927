/// @file vdb_grid_openvdb.cpp
/// @brief Scalar OpenVDB grids to and from dense lattices, for the `hessian` node's `file`: the
///        module libwellspaced_fields_openvdb, loaded by vdb_grid.cpp on first use. With
///        csg/src/voxelize_openvdb.cpp, the only translation unit that includes OpenVDB headers.
#include <openvdb/openvdb.h>

#include <cmath>
#include <string>

#include "wellspaced/errors.h"
#include "vdb_grid_module.h"

namespace wellspaced {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw InputError(path + ": " + what); }

/// The lattice of a float or double grid over its active voxels' bounding box.
template <class GridT>
ScalarLattice<3> toLattice(const GridT& grid, const std::string& path) {
  const openvdb::math::Transform& transform = grid.transform();
  const openvdb::CoordBBox box = grid.evalActiveVoxelBoundingBox();
  if (box.empty()) fail(path, "grid \"" + grid.getName() + "\" has no active voxel");
  ScalarLattice<3> out;
  const openvdb::Vec3d origin = transform.indexToWorld(box.min());
  out.spacing = transform.voxelSize()[0];
  bool axisAligned = transform.isLinear() && out.spacing > 0;
  for (int k = 0; k < 3 && axisAligned; ++k) {
    openvdb::Coord step = box.min();
    step[k] += 1;
    const openvdb::Vec3d d = transform.indexToWorld(step) - origin;
    for (int j = 0; j < 3; ++j)
      axisAligned = axisAligned && std::abs(d[j] - (j == k ? out.spacing : 0.0)) <= 1e-9 * out.spacing;
  }
  if (!axisAligned)
    fail(path, "grid \"" + grid.getName() + "\": expected a transform that is a uniform scale and a translation");
  double points = 1;
  for (int k = 0; k < 3; ++k) {
    out.origin[k] = origin[k];
    out.dims[k] = box.dim()[k];
    points *= out.dims[k];
    if (out.dims[k] < 4)
      fail(path, "grid \"" + grid.getName() + "\": expected at least 4 voxels along every axis, got " +
                     std::to_string(out.dims[k]) + " along axis " + std::to_string(k));
  }
  if (points > double(kMaxLatticePoints))
    fail(path, "grid \"" + grid.getName() + "\" spans " + std::to_string(std::uint64_t(points)) +
                   " voxels, more than the limit " + std::to_string(kMaxLatticePoints));
  out.values.resize(out.size());
  const auto accessor = grid.getConstAccessor();
  for (int z = 0; z < out.dims[2]; ++z)
    for (int y = 0; y < out.dims[1]; ++y)
      for (int x = 0; x < out.dims[0]; ++x) {
        const double v = accessor.getValue(box.min().offsetBy(x, y, z));
        if (!std::isfinite(v)) fail(path, "grid \"" + grid.getName() + "\" holds a value that is not finite");
        out.values[out.index({x, y, z})] = v;
      }
  return out;
}

}  // namespace

// The implementations behind data_fields.h's functions (their names there are vdb_grid.cpp's).
namespace openvdb_module {

ScalarLattice<3> readVdbScalarGrid(const std::string& path, const std::string& gridName) {
  openvdb::initialize();
  openvdb::GridPtrVecPtr grids;
  try {
    openvdb::io::File file(path);
    file.open();
    grids = file.getGrids();
    file.close();
  } catch (const openvdb::Exception& e) {
    fail(path, std::string("cannot read the OpenVDB file (") + e.what() + ")");
  }
  for (const openvdb::GridBase::Ptr& g : *grids) {
    if (!gridName.empty() && g->getName() != gridName) continue;
    if (const auto f = openvdb::gridPtrCast<openvdb::FloatGrid>(g)) return toLattice(*f, path);
    if (const auto d = openvdb::gridPtrCast<openvdb::DoubleGrid>(g)) return toLattice(*d, path);
    if (!gridName.empty()) fail(path, "grid \"" + gridName + "\" is of type " + g->type() + ", expected float or double");
  }
  if (gridName.empty()) fail(path, "expected a float or double grid, the file has none");
  fail(path, "the file has no grid named \"" + gridName + "\"");
}

void writeVdbScalarGrid(const ScalarLattice<3>& lattice, const std::string& path, const std::string& gridName) {
  openvdb::initialize();
  const openvdb::DoubleGrid::Ptr grid = openvdb::DoubleGrid::create(0.0);
  grid->setName(gridName);
  openvdb::math::Transform::Ptr transform = openvdb::math::Transform::createLinearTransform(lattice.spacing);
  transform->postTranslate(openvdb::Vec3d(lattice.origin[0], lattice.origin[1], lattice.origin[2]));
  grid->setTransform(transform);
  auto accessor = grid->getAccessor();
  for (int z = 0; z < lattice.dims[2]; ++z)
    for (int y = 0; y < lattice.dims[1]; ++y)
      for (int x = 0; x < lattice.dims[0]; ++x)
        accessor.setValueOn(openvdb::Coord(x, y, z), lattice.values[lattice.index({x, y, z})]);
  try {
    openvdb::io::File file(path);
    file.write({grid});
    file.close();
  } catch (const openvdb::Exception& e) {
    fail(path, std::string("cannot write the OpenVDB file (") + e.what() + ")");
  }
}

}  // namespace openvdb_module

}  // namespace wellspaced

extern "C" __attribute__((visibility("default"))) const wellspaced::VdbGridModule* wellspacedVdbGridModule() {
  namespace m = wellspaced::openvdb_module;
  static const wellspaced::VdbGridModule table{m::readVdbScalarGrid, m::writeVdbScalarGrid};
  return &table;
}
