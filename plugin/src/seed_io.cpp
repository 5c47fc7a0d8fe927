#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "files.h"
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

void writeSeeds(const SeedSet& seeds, const std::string& path) {
  const SeedFormat format = seedFormatFor(path);
  AtomicFile f(path);
  if (format == SeedFormat::Xyz) {
    for (const auto& p : seeds.points) f.print("{:.17g} {:.17g} {:.17g}\n", p[0], p[1], p[2]);
    f.commit();
    return;
  }
  const bool features = !seeds.featureDimension.empty();
  if (!features) {
    writeDoublePly(f, seeds.points.size(), {"x", "y", "z", "spacing"}, [&](std::size_t i, double* v) {
      const auto& p = seeds.points[i];
      v[0] = p[0];
      v[1] = p[1];
      v[2] = p[2];
      v[3] = seeds.spacing.empty() ? 0.0 : seeds.spacing[i];
    });
    f.commit();
    return;
  }
  // Packed rows: 4 doubles, the dimension byte and 3 ints (little-endian, as this machine).
  f.write(fmt::format("ply\nformat binary_little_endian 1.0\ncomment wellspaced {}\nelement vertex {}\n"
                      "property double x\nproperty double y\nproperty double z\nproperty double spacing\n"
                      "property uchar dimension\nproperty int surface0\nproperty int surface1\n"
                      "property int surface2\nend_header\n",
                      kVersion, seeds.points.size()));
  constexpr std::size_t kRow = 4 * sizeof(double) + 1 + 3 * sizeof(std::int32_t), kRowsPerBlock = 65536;
  std::vector<char> block(kRow * kRowsPerBlock);
  std::size_t filled = 0;
  for (std::size_t i = 0; i < seeds.points.size(); ++i) {
    char* row = block.data() + filled * kRow;
    const double v[4] = {seeds.points[i][0], seeds.points[i][1], seeds.points[i][2],
                         seeds.spacing.empty() ? 0.0 : seeds.spacing[i]};
    std::memcpy(row, v, sizeof v);
    row[sizeof v] = char(seeds.featureDimension[i]);
    std::int32_t ids[3] = {-1, -1, -1};
    if (i < seeds.surfaces.size())
      for (int k = 0; k < 3; ++k) ids[k] = std::int32_t(seeds.surfaces[i][k]);
    std::memcpy(row + sizeof v + 1, ids, sizeof ids);
    if (++filled == kRowsPerBlock) {
      f.write(block.data(), filled * kRow);
      filled = 0;
    }
  }
  f.write(block.data(), filled * kRow);
  f.commit();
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
