#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "files.h"
#include "seed_writer.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

SeedFormat seedFormatFor(const std::string& path) {
  const std::string ext = extensionOf(path);
  if (ext == "xyz") return SeedFormat::Xyz;
  if (ext == "ply") return SeedFormat::Ply;
  throw InputError(path + ": expected an output name ending in .xyz or .ply, got \"." + ext + "\"");
}

void writeFileAtomically(const std::string& path, const std::string& contents) {
  AtomicFile f(path);
  f.write(contents);
  f.commit();
}

namespace {

/// A binary little-endian PLY whose vertices have the given double properties; row(i, values)
/// fills the properties of vertex i.
template <class Row>
void writeDoublePly(AtomicFile& f, std::size_t count, const std::vector<const char*>& properties, Row&& row) {
  static_assert(sizeof(double) == 8, "PLY doubles are 8 bytes");
  std::string header = fmt::format("ply\nformat binary_little_endian 1.0\ncomment wellspaced {}\nelement vertex {}\n",
                                   kVersion, count);
  for (const char* p : properties) header += fmt::format("property double {}\n", p);
  f.write(header + "end_header\n");
  const std::size_t width = properties.size(), rowsPerBlock = 65536;
  std::vector<double> block(width * rowsPerBlock);
  std::size_t filled = 0;
  for (std::size_t i = 0; i < count; ++i) {
    row(i, block.data() + filled * width);
    if (++filled == rowsPerBlock) {
      f.write(block.data(), filled * width * sizeof(double));
      filled = 0;
    }
  }
  f.write(block.data(), filled * width * sizeof(double));
}

}  // namespace

std::string seedPlyHeader(std::uint64_t count, bool features, std::size_t* countOffset) {
  std::string header = fmt::format("ply\nformat binary_little_endian 1.0\ncomment wellspaced {}\nelement vertex ", kVersion);
  if (countOffset) *countOffset = header.size();
  header += fmt::format("{:0{}d}\nproperty double x\nproperty double y\nproperty double z\nproperty double spacing\n",
                        count, kPlyCountDigits);
  if (features) header += "property uchar dimension\nproperty int surface0\nproperty int surface1\nproperty int surface2\n";
  return header + "end_header\n";
}

void putSeedPlyRow(char* row, const std::array<double, 3>& p, double spacing, bool features, std::uint8_t dimension,
                   const std::array<int, 3>& surfaces) {
  // Packed rows: 4 doubles and, with features, the dimension byte and 3 ints (little-endian, as
  // this machine).
  static_assert(sizeof(double) == 8, "PLY doubles are 8 bytes");
  const double v[4] = {p[0], p[1], p[2], spacing};
  std::memcpy(row, v, sizeof v);
  if (features) {
    row[sizeof v] = char(dimension);
    const std::int32_t ids[3] = {surfaces[0], surfaces[1], surfaces[2]};
    std::memcpy(row + sizeof v + 1, ids, sizeof ids);
  }
}

SeedFileWriter::SeedFileWriter(const std::string& path, bool features)
    : ply_(seedFormatFor(path) == SeedFormat::Ply), features_(features), file_(path) {}

void SeedFileWriter::add(const std::array<double, 3>& p, double spacing, std::uint8_t dimension,
                         const std::array<int, 3>& surfaces) {
  ++count_;
  if (!ply_) {
    file_.print("{:.17g} {:.17g} {:.17g}\n", p[0], p[1], p[2]);
    return;
  }
  const std::size_t rowBytes = seedPlyRowBytes(features_);
  if (filled_ + rowBytes > rows_.size()) flushRows();
  putSeedPlyRow(rows_.data() + filled_, p, spacing, features_, dimension, surfaces);
  filled_ += rowBytes;
}

void SeedFileWriter::flushRows() {
  if (!headerWritten_) {
    file_.write(seedPlyHeader(0, features_, &countOffset_));
    headerWritten_ = true;
  }
  file_.write(rows_.data(), filled_);
  filled_ = 0;
}

void SeedFileWriter::commit() {
  if (ply_) {
    if (count_ == 0) features_ = false;  // as writeSeeds of an empty set (no feature dimensions)
    flushRows();
    file_.overwrite(countOffset_, fmt::format("{:0{}d}", count_, kPlyCountDigits));
  }
  file_.commit();
}

PositionedPlyWriter::PositionedPlyWriter(const std::string& path, bool features)
    : features_(features), file_(path) {}

void PositionedPlyWriter::begin(std::uint64_t rows) {
  // As writeSeeds: a file of no seeds has no feature columns.
  features_ = features_ && rows > 0;
  const std::string header = seedPlyHeader(rows, features_);
  headerBytes_ = header.size();
  file_.write(header);
  file_.flush();
}

void PositionedPlyWriter::writeRows(std::uint64_t first, const char* rows, std::size_t n) {
  file_.writeAt(headerBytes_ + std::size_t(first) * rowBytes(), rows, n * rowBytes());
}

void PositionedPlyWriter::commit() { file_.commit(); }

void writeSeeds(const SeedSet& seeds, const std::string& path) {
  const bool features = !seeds.featureDimension.empty();
  SeedFileWriter writer(path, features);
  const std::array<int, 3> none{-1, -1, -1};
  for (std::size_t i = 0; i < seeds.points.size(); ++i)
    writer.add(seeds.points[i], seeds.spacing.empty() ? 0.0 : seeds.spacing[i], features ? seeds.featureDimension[i] : 3,
               i < seeds.surfaces.size() ? seeds.surfaces[i] : none);
  writer.commit();
}

void writeStars(const PlummerSampling& model, const PlummerStars& stars, const std::string& path) {
  const SeedFormat format = seedFormatFor(path);
  const bool velocities = !stars.velocities.empty();
  AtomicFile f(path);
  if (format == SeedFormat::Xyz) {
    for (std::size_t i = 0; i < stars.positions.size(); ++i) {
      const Vec<3>& p = stars.positions[i];
      f.print("{:.17g} {:.17g} {:.17g}", p[0], p[1], p[2]);
      if (velocities) f.print(" {:.17g} {:.17g} {:.17g}", stars.velocities[i][0], stars.velocities[i][1], stars.velocities[i][2]);
      f.print("\n");
    }
  } else {
    std::vector<const char*> properties = {"x", "y", "z", "spacing"};
    if (velocities) properties.insert(properties.end(), {"vx", "vy", "vz"});
    const double starCount = double(model.stars);
    writeDoublePly(f, stars.positions.size(), properties, [&](std::size_t i, double* v) {
      const Vec<3>& p = stars.positions[i];
      for (int k = 0; k < 3; ++k) v[k] = p[k];
      v[3] = plummerSpacing(distance(p, model.center), starCount, model.scale);
      if (velocities)
        for (int k = 0; k < 3; ++k) v[4 + k] = stars.velocities[i][k];
    });
  }
  f.commit();
}

}  // namespace wellspaced
