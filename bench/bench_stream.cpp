// generate --stream at scale: the unit cube at constant spacing h = cbrt(0.592 / SEEDS) (about
// SEEDS seeds) written to .ply block by block, with the seconds, the peak resident set (VmHWM)
// and the bytes of it per seed; then, up to 1e7 seeds, the same scene generated in memory and
// written by writeSeeds, and the two files compared byte for byte. The files are removed.
//   bench_stream [SEEDS [THREADS [DIR]]]   default 1e8 seeds, 2 threads, /tmp
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "peak_rss.h"
#include "wellspaced/wellspaced.h"

namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

wellspaced::Scene cubeScene(double h) {
  char json[200];
  std::snprintf(json, sizeof json,
                R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}}, "spacing": {"constant": %.17g}})", h);
  return wellspaced::parseScene(json, "cube");
}

/// Whether two files hold the same bytes (read in chunks: they can be larger than the memory).
bool sameFiles(const std::string& a, const std::string& b) {
  if (std::filesystem::file_size(a) != std::filesystem::file_size(b)) return false;
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  std::vector<char> ba(1 << 22), bb(1 << 22);
  while (fa && fb) {
    fa.read(ba.data(), std::streamsize(ba.size()));
    fb.read(bb.data(), std::streamsize(bb.size()));
    if (fa.gcount() != fb.gcount() || !std::equal(ba.begin(), ba.begin() + fa.gcount(), bb.begin())) return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const double target = argc > 1 ? std::atof(argv[1]) : 1e8;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 2;
  const std::string dir = argc > 3 ? argv[3] : "/tmp";
  const std::string tag = std::to_string(::getpid());
  const std::string streamed = dir + "/wellspaced-stream-" + tag + ".ply", memory = dir + "/wellspaced-memory-" + tag + ".ply";
  const double h = std::cbrt(0.592 / target);
  wellspaced::GenerateOptions o;
  o.threads = threads;
  o.maxPoints = std::uint64_t(2 * target);  // the boundary seeds come on top of the interior's

  wellspaced::bench::resetPeakRss();
  auto t0 = Clock::now();
  wellspaced::Scene scene = cubeScene(h);
  const wellspaced::Report r = wellspaced::generateToFile(scene, o, streamed);
  const double secondsStreamed = seconds(t0);
  const double peak = wellspaced::bench::peakRssBytes();
  const auto& g = r.generation;
  std::printf("stream: cube h=%.5g, %d threads: %llu seeds in %.1f s (octree %.1f, filter %.1f, write %.1f), "
              "peak RSS %.0f MiB = %.1f bytes/seed, file %.2f GB (%.1f bytes/seed), %llu leaves, %llu tiles at level %d\n",
              h, threads, static_cast<unsigned long long>(r.points), secondsStreamed, g.secondsOctree, g.secondsFilter,
              r.secondsWrite, peak / 1048576.0, peak / double(r.points), double(std::filesystem::file_size(streamed)) / 1e9,
              double(std::filesystem::file_size(streamed)) / double(r.points),
              static_cast<unsigned long long>(g.octreeLeaves), static_cast<unsigned long long>(g.tiles), g.tileLevel);
  if (target <= 1e7) {
    wellspaced::bench::resetPeakRss();
    t0 = Clock::now();
    wellspaced::Scene again = cubeScene(h);
    const wellspaced::SeedSet seeds = wellspaced::generate(again, o);
    wellspaced::writeSeeds(seeds, memory);
    const double secondsMemory = seconds(t0);
    const double memoryPeak = wellspaced::bench::peakRssBytes();
    std::printf("memory: %zu seeds in %.1f s, peak RSS %.0f MiB = %.1f bytes/seed; files %s\n", seeds.points.size(),
                secondsMemory, memoryPeak / 1048576.0, memoryPeak / double(seeds.points.size()),
                sameFiles(streamed, memory) ? "identical" : "DIFFER");
    std::remove(memory.c_str());
  }
  std::remove(streamed.c_str());
  return 0;
}
