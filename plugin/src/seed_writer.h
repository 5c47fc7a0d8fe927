/// @file seed_writer.h
/// @brief Seeds written one at a time, as writeSeeds writes them (which uses it): .xyz text or
///        binary little-endian .ply, through an AtomicFile. The PLY vertex count has a fixed
///        width (kPlyCountDigits digits, zero-padded), written as 0 and patched on commit, so a
///        stream of seeds of unknown count gives the same bytes as a seed set written at once.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "files.h"

namespace wellspaced {

/// Digits of the PLY vertex count: any 64-bit count fits.
constexpr int kPlyCountDigits = 20;

/// The header of a seed .ply of count vertices; countOffset: where the count's digits start.
std::string seedPlyHeader(std::uint64_t count, bool features, std::size_t* countOffset = nullptr);

/// Bytes of a seed .ply row: x, y, z, spacing and, with features, the dimension and 3 surfaces.
constexpr std::size_t seedPlyRowBytes(bool features) { return 4 * 8 + (features ? 1 + 3 * 4 : 0); }

/// Write row i of a seed .ply (seedPlyRowBytes(features) bytes at row).
void putSeedPlyRow(char* row, const std::array<double, 3>& p, double spacing, bool features, std::uint8_t dimension,
                   const std::array<int, 3>& surfaces);

/// @brief A seed .ply whose rows are written at their places, from several threads at once,
/// once their count is known: the bytes of writeSeeds of the same seeds, without holding them.
class PositionedPlyWriter {
 public:
  /// Create the (temporary) file, before any work. @param path ending in .ply
  /// @throw InputError if the file cannot be created (message names it)
  PositionedPlyWriter(const std::string& path, bool features);
  /// Write the header of `rows` vertices (once, before writeRows). @throw InputError on a write error
  void begin(std::uint64_t rows);
  /// Rows [first, first + n): packed by the caller, n * rowBytes() bytes. Thread-safe for
  /// disjoint ranges. @throw InputError on a write error
  void writeRows(std::uint64_t first, const char* rows, std::size_t n);
  std::size_t rowBytes() const { return seedPlyRowBytes(features_); }
  /// Give the file its name, all rows written. @throw InputError
  void commit();

 private:
  bool features_;
  std::size_t headerBytes_ = 0;
  AtomicFile file_;
};

class SeedFileWriter {
 public:
  /// @param path ending in .xyz or .ply
  /// @param features whether the PLY rows carry the feature dimension and surfaces (see SeedSet);
  ///        a file of no seeds has none (as an empty SeedSet: its header is written with the
  ///        first rows)
  /// @throw InputError for another extension or if the file cannot be created (message names it)
  SeedFileWriter(const std::string& path, bool features);

  /// Append one seed (2D seeds have z = 0). @throw InputError on a write error
  void add(const std::array<double, 3>& p, double spacing, std::uint8_t dimension, const std::array<int, 3>& surfaces);

  /// Write what is buffered, patch the count, give the file its name. @throw InputError
  void commit();

 private:
  void flushRows();

  bool ply_ = true;  // before file_: a bad extension is refused before the file is created
  bool features_ = false;
  AtomicFile file_;
  std::uint64_t count_ = 0;
  bool headerWritten_ = false;
  std::size_t countOffset_ = 0;  ///< where the PLY header's count is
  std::vector<char> rows_ = std::vector<char>(std::size_t{1} << 22);  ///< PLY rows not written yet ...
  std::size_t filled_ = 0;                                             ///< ... in its first bytes
};

}  // namespace wellspaced
