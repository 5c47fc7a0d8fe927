/// @file openvdb_module.h
/// @brief The parts of the library that use OpenVDB live in shared modules loaded on first use:
///        loading libopenvdb binds about 66,000 symbols, 55 ms of every process on the benchmark
///        machine, which most runs (no `boundary` or `feature_size` term) never need.
#pragma once

#include <string>

namespace wellspaced {

/// @brief Load the module `fileName` (once; it is never unloaded) and find its `symbol`. The
/// module is looked for in the directory of the shared object holding `anchor` (the caller's own
/// library, beside which the build puts its modules), then by the dynamic linker's search.
/// @param anchor the address of a function of the caller's library
/// @param fileName the module's file name, e.g. "libwellspaced_csg_openvdb.so"
/// @param symbol an extern "C" symbol of the module
/// @throw std::runtime_error naming the module and the loader's reason when it cannot be loaded
///        or lacks the symbol
void* openVdbModuleSymbol(const void* anchor, const std::string& fileName, const char* symbol);

}  // namespace wellspaced
