/// @file samples_reader.h
/// @brief Internal: the reader of the `samples` spacing node's files.
#pragma once

#include <string>

#include "wellspaced/fields/data_fields.h"

namespace wellspaced {

/// @brief Read spacing samples: CSV (one sample a line, D coordinates then the spacing,
/// separated by commas; an optional first line naming the columns x, y, [z,] spacing in any
/// order; blank lines and lines starting with # are skipped) or PLY (whatever readSeeds reads,
/// with a vertex property `spacing`; a 2D scene ignores z).
/// @param path the file; its extension (.csv or .ply) chooses the format
/// @throw InputError "PATH: ..." naming the line (CSV) or vertex (PLY) for malformed files, a
///        missing column, a non-finite coordinate, a spacing that is not positive, or no sample
template <int D>
SpacingSamples<D> readSpacingSamples(const std::string& path);

}  // namespace wellspaced
