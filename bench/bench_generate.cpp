// Throughput of the whole generate pipeline (scene to binary .ply) against the floor: the same
// number of uniform random points written the same way, measured in the same run; then where the
// time and the memory go, phase by phase.
//   bench_generate [THREADS [MAX_SEEDS]]   THREADS 0: all cores; MAX_SEEDS: skip larger cubes
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "peak_rss.h"
#include "wellspaced/generator/random.h"
#include "wellspaced/wellspaced.h"

namespace {

using wellspaced::bench::peakRssBytes;
using wellspaced::bench::resetPeakRss;
using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

/// Seconds to draw n uniform points in the unit cube and write them as binary .ply (the best of
/// three runs: the file system's timing varies).
double uniformFloorOnce(std::size_t n, const std::string& path) {
  const auto t0 = Clock::now();
  wellspaced::SeedSet s;
  s.points.resize(n);
  s.spacing.assign(n, 0.0);
  std::uint64_t h = 12345;
  for (auto& p : s.points)
    for (double& c : p) c = wellspaced::unitInterval(h = wellspaced::mix64(h));
  wellspaced::writeSeeds(s, path);
  return seconds(t0);
}

double uniformFloor(std::size_t n, const std::string& path) {
  return std::min({uniformFloorOnce(n, path), uniformFloorOnce(n, path), uniformFloorOnce(n, path)});
}

struct Row {
  std::string workload;
  wellspaced::Report report;
  double seconds = 0;       ///< the whole pipeline: parse, generate, write
  double secondsWrite = 0;  ///< of which writing the .ply
  double floor = 0;
  double peakBytes = 0;     ///< peak resident set of the pipeline (0: unknown)
};

Row runScene(const std::string& name, const std::string& json, int threads, const std::string& path) {
  Row row;
  row.workload = name;
  const bool peakKnown = resetPeakRss();
  const auto t0 = Clock::now();
  wellspaced::Scene scene = wellspaced::parseScene(json, name);
  wellspaced::GenerateOptions o;
  o.threads = threads;
  wellspaced::SeedSet seeds = wellspaced::generate(scene, o);
  const auto tw = Clock::now();
  wellspaced::writeSeeds(seeds, path);
  row.secondsWrite = seconds(tw);
  row.seconds = seconds(t0);
  row.peakBytes = peakKnown ? peakRssBytes() : 0;
  row.report = seeds.report;
  const std::size_t n = seeds.points.size();
  seeds = wellspaced::SeedSet{};  // the floor's memory is not the pipeline's
  row.floor = uniformFloor(n, path);
  std::remove(path.c_str());
  return row;
}

std::string cubeScene(double h) {
  return R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}}, "spacing": {"constant": )" + std::to_string(h) + "}}";
}

}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 0;
  const double maxSeeds = argc > 2 ? std::atof(argv[2]) : 1e7;
  const std::string path = "/tmp/wellspaced-bench-" + std::to_string(::getpid()) + ".ply";
  // A maximal set at constant spacing h has about 0.59 / h^3 points per unit volume (measured).
  std::vector<Row> rows;
  for (double n : {1e5, 1e6, 1e7}) {
    if (n > maxSeeds) continue;
    const double h = std::cbrt(0.592 / n);
    char name[64];
    std::snprintf(name, sizeof name, "cube h=%.4g", h);
    rows.push_back(runScene(name, cubeScene(h), threads, path));
  }
  rows.push_back(runScene("graded CSG",
                          R"({"domain": {"difference": [{"box": {"min": [0,0,0], "max": [1,1,1]}},
                                 {"sphere": {"center": [0.5,0.5,1], "radius": 0.3}}]},
                              "spacing": {"min": [{"constant": 0.02},
                                 {"boundary": {"size": 0.01, "grading": 0.3}},
                                 {"point": {"at": [0.3,0.3,0.3], "size": 0.002, "grading": 0.3}}]}})",
                          threads, path));
  std::printf("%-18s %10s %9s %12s %14s %11s %12s\n", "workload", "seeds", "seconds", "seeds/s", "uniform ratio",
              "cand/seed", "peak B/seed");
  for (const Row& r : rows) {
    const auto& g = r.report.generation;
    std::printf("%-18s %10llu %9.3f %12.4g %14.2f %11.2f %12.1f\n", r.workload.c_str(),
                static_cast<unsigned long long>(r.report.points), r.seconds, double(r.report.points) / r.seconds,
                r.seconds / r.floor, double(g.candidates) / double(r.report.points),
                r.peakBytes / double(r.report.points));
  }
  // Phases (wall seconds); "filter" splits into the workers' thread seconds for drawing and
  // ordering the candidates, loading the neighbours' seeds, the greedy selection and the gap
  // filling.
  std::printf("\n%-18s %8s %8s %8s %8s %8s %8s %8s %8s | %8s %8s %8s %8s\n", "phases (s)", "grid", "boundary", "octree",
              "filter", "merge", "write", "other", "us/seed", "cand", "halo", "select", "gaps");
  for (const Row& r : rows) {
    const auto& g = r.report.generation;
    const double known = r.report.secondsLipschitz + r.report.secondsGrid + r.report.boundary.seconds +
                         g.secondsOctree + g.secondsFilter + g.secondsMerge + r.secondsWrite;
    std::printf("%-18s %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f | %8.3f %8.3f %8.3f %8.3f\n", r.workload.c_str(),
                r.report.secondsGrid, r.report.boundary.seconds, g.secondsOctree, g.secondsFilter, g.secondsMerge,
                r.secondsWrite, r.seconds - known, r.seconds / double(r.report.points) * 1e6, g.cpuSecondsCandidates,
                g.cpuSecondsHalo, g.cpuSecondsSelect, g.cpuSecondsGaps);
  }
  const Row& reference = rows[std::min<std::size_t>(1, rows.size() - 1)];
  std::printf("uniform floor: %.3g s per 1e6 points; threads %d; peak RSS %.0f MiB\n",
              reference.floor / double(reference.report.points) * 1e6, threads, peakRssMiB());
  return 0;
}
