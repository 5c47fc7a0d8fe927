// Cost of the balanced octree alone on the workloads of bench_generate (the unit cube at constant
// spacing for about 1e6 and 1e7 seeds, the graded box minus sphere), with 1 and N threads: the
// best of three builds (wall and CPU seconds: the CPU time is what a build costs on a shared
// machine), the leaves per second, and a checksum of the leaves that must not depend on the
// thread count.  Usage: bench_octree [THREADS [WORKLOAD]]  (default 2 threads, every
// workload; WORKLOAD: a part of the names below, e.g. "graded")
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "wellspaced/csg/voxelize.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/octree.h"
#include "wellspaced/generator/random.h"

namespace {

using namespace wellspaced;
using Clock = std::chrono::steady_clock;

double cpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

CsgNode<3> boxNode(const Vec<3>& lo, const Vec<3>& hi) {
  CsgNode<3> n;
  n.op = CsgOp::Box;
  n.box = {lo, hi};
  return n;
}

struct Workload {
  std::string name;
  std::unique_ptr<CsgDomain<3>> domain;
  FieldPtr<3> field;
  double scale = 1;
};

/// bench_generate's cube: a maximal set at constant spacing h has about 0.592 / h^3 points.
Workload cube(double seeds) {
  Workload w;
  const double h = std::cbrt(0.592 / seeds);
  char name[64];
  std::snprintf(name, sizeof name, "cube h=%.4g", h);
  w.name = name;
  w.domain = std::make_unique<CsgDomain<3>>(boxNode(Vec<3>::filled(0), Vec<3>::filled(1)));
  w.field = makeConstantField<3>(h);
  return w;
}

/// bench_generate's graded CSG scene, its distance grid made as the generate command makes it.
Workload gradedCsg() {
  Workload w;
  w.name = "graded CSG";
  CsgNode<3> ball;
  ball.op = CsgOp::Sphere;
  ball.center = Vec<3>{{0.5, 0.5, 1}};
  ball.radius = 0.3;
  CsgNode<3> difference;
  difference.op = CsgOp::Difference;
  difference.children = {boxNode(Vec<3>::filled(0), Vec<3>::filled(1)), ball};
  w.domain = std::make_unique<CsgDomain<3>>(difference);
  std::vector<FieldPtr<3>> terms;
  terms.push_back(makeConstantField<3>(0.02));
  terms.push_back(makeBoundaryFeature<3>(0.01, 0.3));
  terms.push_back(makePointFeature<3>(Vec<3>::filled(0.3), 0.002, 0.3));
  w.field = makeMinField<3>(std::move(terms));
  const AABB<3> box = w.domain->bounds();
  VoxelizeOptions vo;
  vo.voxelSize = std::min(w.field->boundaryResolution(1) / 2.5, w.domain->bounds().maxExtent() / 64);  // as generate
  const double reach = w.field->boundaryReach(box, std::numeric_limits<double>::infinity());
  vo.bandWidth = std::min(reach, 2 * box.halfDiagonal()) + 2 * vo.voxelSize;
  w.field->bindBoundary(voxelizeDomain(*w.domain, vo));
  const double alpha = boundLipschitz(*w.field, box).alpha;
  w.scale = alpha >= 0.4 ? 0.4 / alpha : 1;
  return w;
}

struct Timing {
  double seconds = std::numeric_limits<double>::infinity();
  double cpu = std::numeric_limits<double>::infinity();
  std::uint64_t leaves = 0, balanceSplits = 0, checksum = 0;
  int depth = 0;
  OctreeStats stats;  ///< of the fastest build
};

std::uint64_t checksum(const OctreeLeaves& leaves, std::uint64_t h = 0) {
  for (const OctreeLeaf& leaf : leaves)
    h = mix64(h ^ leaf.code ^ std::uint64_t(leaf.level) << 58 ^ std::uint64_t(leaf.inside) << 63);
  return h;
}

Timing build(const Workload& w, int threads) {
  OctreeOptions o;
  o.threads = threads;
  Timing t;
  for (int run = 0; run < 3; ++run) {
    const auto t0 = Clock::now();
    const double c0 = cpuSeconds();
    const BalancedOctree<3> tree(*w.domain, *w.field, w.scale, o);
    const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    if (seconds < t.seconds) t.stats = tree.stats();
    t.seconds = std::min(t.seconds, seconds);
    t.cpu = std::min(t.cpu, cpuSeconds() - c0);
    t.leaves = tree.leaves().size();
    t.balanceSplits = tree.balanceSplits();
    t.depth = tree.depth();
    t.checksum = checksum(tree.leaves());
  }
  return t;
}

/// The tree built block by block (the streaming mode's way): every node of one level in Morton
/// order, the leaves' checksum chained over the blocks.
struct BlockTiming {
  std::string workload;
  int level = 0;
  double seconds = 0;
  std::uint64_t largestBlock = 0, checksum = 0;
};

BlockTiming buildByBlocks(const Workload& w, int threads, int level) {
  OctreeOptions o;
  o.threads = threads;
  o.blockLevel = level;
  BlockTiming t;
  t.level = level;
  const auto t0 = Clock::now();
  for (std::uint64_t code = 0; code < (std::uint64_t{1} << (3 * level)); ++code) {
    o.blockCode = code;
    const BalancedOctree<3> block(*w.domain, *w.field, w.scale, o);
    t.largestBlock = std::max<std::uint64_t>(t.largestBlock, block.leaves().size());
    t.checksum = checksum(block.leaves(), t.checksum);
  }
  t.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  const int threads = argc > 1 ? std::atoi(argv[1]) : 2;
  std::vector<Workload> workloads;
  const std::string only = argc > 2 ? argv[2] : "";
  for (double seeds : {1e6, 1e7})
    if (only.empty() || cube(seeds).name.find(only) != std::string::npos) workloads.push_back(cube(seeds));
  if (only.empty() || std::string("graded CSG").find(only) != std::string::npos) workloads.push_back(gradedCsg());
  std::printf("%-14s %10s %9s %6s %10s %10s %10s %12s %8s %18s\n", "workload", "leaves", "balance", "depth",
              "1 thread s", "N thread s", "N cpu s", "leaves/s (N)", "speed-up", "checksum");
  std::vector<OctreeStats> phases;
  std::vector<BlockTiming> blocks;
  std::vector<bool> sameByBlocks;
  std::vector<double> blockRatio;  ///< the blocks' time over the whole tree's
  for (const Workload& w : workloads) {
    const Timing one = build(w, 1);
    const Timing many = build(w, threads);
    phases.push_back(many.stats);
    for (int level = 1; level <= std::min(2, many.stats.coarsestLeafLevel); ++level) {
      blocks.push_back(buildByBlocks(w, threads, level));
      blocks.back().workload = w.name;
      sameByBlocks.push_back(blocks.back().checksum == many.checksum);
      blockRatio.push_back(blocks.back().seconds / many.seconds);
    }
    std::printf("%-14s %10llu %9llu %6d %10.4f %10.4f %10.4f %12.4g %8.2f %18llx%s\n", w.name.c_str(),
                (unsigned long long)many.leaves, (unsigned long long)many.balanceSplits, many.depth, one.seconds,
                many.seconds, many.cpu, double(many.leaves) / many.seconds, one.seconds / many.seconds,
                (unsigned long long)many.checksum, one.checksum == many.checksum ? "" : "  DIFFERS FROM 1 THREAD");
  }
  std::printf("threads %d; peak RSS %.0f MiB\n", threads, peakRssMiB());
  std::printf("%-14s %10s %10s %10s %10s %10s %10s %10s\n", "phases (N)", "split s", "balance s", "leaves s",
              "splits", "evaluated", "forced", "classified");
  for (std::size_t i = 0; i < workloads.size(); ++i) {
    const OctreeStats& s = phases[i];
    std::printf("%-14s %10.4f %10.4f %10.4f %10llu %10llu %10llu %10llu\n", workloads[i].name.c_str(), s.secondsSplit,
                s.secondsBalance, s.secondsLeaves, (unsigned long long)s.internalNodes,
                (unsigned long long)s.boundEvaluations, (unsigned long long)s.forcedSplits,
                (unsigned long long)s.classifications);
  }
  std::printf("%-14s %10s %10s %10s %14s %12s\n", "blocks (N)", "level", "seconds", "time ratio", "largest block",
              "same leaves");
  for (std::size_t i = 0; i < blocks.size(); ++i)
    std::printf("%-14s %10d %10.4f %10.2f %14llu %12s\n", blocks[i].workload.c_str(), blocks[i].level,
                blocks[i].seconds, blockRatio[i], (unsigned long long)blocks[i].largestBlock,
                sameByBlocks[i] ? "yes" : "NO");
  return 0;
}
