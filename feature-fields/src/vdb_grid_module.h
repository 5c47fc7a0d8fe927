/// @file vdb_grid_module.h
/// @brief The interface between vdb_grid.cpp and the module that reads and writes OpenVDB files
///        (vdb_grid_openvdb.cpp, loaded on first use; see wellspaced/csg/openvdb_module.h).
#pragma once

#include <string>

#include "wellspaced/fields/data_fields.h"

namespace wellspaced {

/// The module's implementations of data_fields.h's OpenVDB functions, by name.
struct VdbGridModule {
  ScalarLattice<3> (*readVdbScalarGrid)(const std::string&, const std::string&);
  void (*writeVdbScalarGrid)(const ScalarLattice<3>&, const std::string&, const std::string&);
};

inline constexpr const char* kVdbGridModuleFile = "libwellspaced_fields_openvdb.so";
inline constexpr const char* kVdbGridModuleSymbol = "wellspacedVdbGridModule";

}  // namespace wellspaced

/// The module's table (extern "C": found by name with dlsym).
extern "C" const wellspaced::VdbGridModule* wellspacedVdbGridModule();
