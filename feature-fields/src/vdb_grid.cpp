/// @file vdb_grid.cpp
/// @brief data_fields.h's OpenVDB files, read and written by the module vdb_grid_openvdb.cpp,
///        loaded on the first call.
#include "vdb_grid_module.h"
#include "wellspaced/csg/openvdb_module.h"

namespace wellspaced {

namespace {

const VdbGridModule& openVdb() {
  return openVdbModuleTable<VdbGridModule>(reinterpret_cast<const void*>(&readVdbScalarGrid), kVdbGridModuleFile,
                                           kVdbGridModuleSymbol);
}

}  // namespace

ScalarLattice<3> readVdbScalarGrid(const std::string& path, const std::string& gridName) {
  return openVdb().readVdbScalarGrid(path, gridName);
}

void writeVdbScalarGrid(const ScalarLattice<3>& lattice, const std::string& path, const std::string& gridName) {
  openVdb().writeVdbScalarGrid(lattice, path, gridName);
}

}  // namespace wellspaced
