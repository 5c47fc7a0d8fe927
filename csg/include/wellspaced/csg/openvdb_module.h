/// @file openvdb_module.h
/// @brief The parts of the library that use OpenVDB live in shared modules loaded on first use:
///        loading libopenvdb binds about 66,000 symbols, 55 ms of every process on the benchmark
///        machine when it was linked (about 40 ms now, opened with RTLD_DEEPBIND: see
///        openvdb_module.cpp), which most runs (no `boundary` or `feature_size` term) never need.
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

/// @brief The table of functions that the module's `symbol`, an extern "C" function returning
/// `const Table*`, gives: loaded on the first call (thread-safe), the same table afterwards. One
/// module per Table type. @throw std::runtime_error as openVdbModuleSymbol
template <class Table>
const Table& openVdbModuleTable(const void* anchor, const char* fileName, const char* symbol) {
  static const Table* const table =
      reinterpret_cast<const Table* (*)()>(openVdbModuleSymbol(anchor, fileName, symbol))();
  return *table;
}

}  // namespace wellspaced
