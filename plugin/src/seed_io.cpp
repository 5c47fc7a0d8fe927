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
  } else {
    writeDoublePly(f, seeds.points.size(), {"x", "y", "z", "spacing"}, [&](std::size_t i, double* v) {
      const auto& p = seeds.points[i];
      v[0] = p[0];
      v[1] = p[1];
      v[2] = p[2];
      v[3] = seeds.spacing.empty() ? 0.0 : seeds.spacing[i];
    });
  }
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
