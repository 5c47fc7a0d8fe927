// Cost of the distance grid: voxelizing a box minus a sphere, and distance() per call.
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "wellspaced/csg/voxelize.h"

int main() {
  using namespace wellspaced;
  using Clock = std::chrono::steady_clock;
  CsgNode<3> box, ball, diff;
  box.op = CsgOp::Box;
  box.box = {Vec<3>{{0, 0, 0}}, Vec<3>{{1, 1, 1}}};
  ball.op = CsgOp::Sphere;
  ball.center = Vec<3>{{0.5, 0.5, 1.0}};
  ball.radius = 0.35;
  diff.op = CsgOp::Difference;
  diff.children = {box, ball};
  const CsgDomain<3> domain(diff);
  VoxelizeOptions o;
  o.voxelSize = 0.005;
  o.bandWidth = 0.05;
  VoxelizeStats st;
  const auto t0 = Clock::now();
  const auto grid = voxelizeDomain(domain, o, &st);
  const double build = std::chrono::duration<double>(Clock::now() - t0).count();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-0.1, 1.1);
  std::vector<Vec<3>> pts(1'000'000);
  for (auto& p : pts) p = Vec<3>{{u(rng), u(rng), u(rng)}};
  double sum = 0;
  const auto t1 = Clock::now();
  for (const auto& p : pts) sum += grid->distance(p);
  const double query = std::chrono::duration<double, std::nano>(Clock::now() - t1).count() / double(pts.size());
  std::printf("voxelize box minus sphere, voxel 0.005, band 0.05: %.2f s, %llu active voxels (estimate %llu), "
              "%.1f MB; distance(): %.0f ns per call (checksum %.6g)\n",
              build, (unsigned long long)st.activeVoxels, (unsigned long long)st.estimatedVoxels,
              double(st.memoryBytes) / 1e6, query, sum);
  return 0;
}
