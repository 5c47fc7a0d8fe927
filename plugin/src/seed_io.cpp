#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>

#include <fmt/format.h>

#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced {

namespace {

std::string extensionOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot + 1);
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

/// A file written under a temporary name beside its destination and renamed on commit().
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path) : path_(path), temp_(path + ".tmp-" + std::to_string(::getpid())) {
    file_ = std::fopen(temp_.c_str(), "wb");
    if (!file_) throw InputError(path_ + ": cannot write the file (" + std::strerror(errno) + ")");
  }
  ~AtomicFile() {
    if (file_) {
      std::fclose(file_);
      std::remove(temp_.c_str());
    }
  }
  void write(const void* data, std::size_t bytes) {
    if (bytes && std::fwrite(data, 1, bytes, file_) != bytes) fail();
  }
  void write(const std::string& s) { write(s.data(), s.size()); }
  void commit() {
    const bool ok = std::fflush(file_) == 0 && std::fclose(file_) == 0;
    file_ = nullptr;
    if (!ok || std::rename(temp_.c_str(), path_.c_str()) != 0) {
      const int err = errno;
      std::remove(temp_.c_str());
      throw InputError(path_ + ": cannot write the file (" + std::strerror(err) + ")");
    }
  }

 private:
  [[noreturn]] void fail() { throw InputError(path_ + ": cannot write the file (" + std::strerror(errno) + ")"); }
  std::string path_, temp_;
  std::FILE* file_ = nullptr;
};

}  // namespace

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

void writeSeeds(const SeedSet& seeds, const std::string& path) {
  const SeedFormat format = seedFormatFor(path);
  AtomicFile f(path);
  if (format == SeedFormat::Xyz) {
    fmt::memory_buffer buf;
    for (const auto& p : seeds.points) {
      fmt::format_to(std::back_inserter(buf), "{:.17g} {:.17g} {:.17g}\n", p[0], p[1], p[2]);
      if (buf.size() > (1 << 20)) {
        f.write(buf.data(), buf.size());
        buf.clear();
      }
    }
    f.write(buf.data(), buf.size());
  } else {
    static_assert(sizeof(double) == 8, "PLY doubles are 8 bytes");
    f.write(fmt::format("ply\nformat binary_little_endian 1.0\ncomment wellspaced {}\nelement vertex {}\n"
                        "property double x\nproperty double y\nproperty double z\nproperty double spacing\n"
                        "end_header\n",
                        kVersion, seeds.points.size()));
    std::vector<double> block;
    block.reserve(4 * 65536);
    for (std::size_t i = 0; i < seeds.points.size(); ++i) {
      const auto& p = seeds.points[i];
      block.insert(block.end(), {p[0], p[1], p[2], seeds.spacing.empty() ? 0.0 : seeds.spacing[i]});
      if (block.size() == block.capacity()) {
        f.write(block.data(), block.size() * sizeof(double));
        block.clear();
      }
    }
    f.write(block.data(), block.size() * sizeof(double));
  }
  f.commit();
}

}  // namespace wellspaced
