// Independent checks of the paper's guarantees, by brute force or a plain uniform grid; they
// share no code with the generator's own conflict search.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <unordered_map>
#include <vector>

#include "wellspaced/csg/vec.h"

namespace wellspaced::test {

/// Smallest ||p - q|| / min(g(p), g(q)) over all pairs (brute force, O(n^2)).
template <int D>
double bruteForceSpacingRatio(const std::vector<Vec<D>>& pts, const std::vector<double>& g) {
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pts.size(); ++i)
    for (std::size_t j = i + 1; j < pts.size(); ++j)
      worst = std::min(worst, distance(pts[i], pts[j]) / std::min(g[i], g[j]));
  return worst;
}

/// The same ratio through a uniform grid of cell gMax (every pair closer than gMax is examined).
template <int D>
double gridSpacingRatio(const std::vector<Vec<D>>& pts, const std::vector<double>& g, double gMax) {
  std::unordered_map<long long, std::vector<std::size_t>> cells;
  auto cellOf = [&](const Vec<D>& p) {
    std::array<long long, D> c;
    for (int i = 0; i < D; ++i) c[i] = (long long)std::floor(p[i] / gMax);
    return c;
  };
  auto keyOf = [](const std::array<long long, D>& c) {
    long long k = 0;
    for (int i = 0; i < D; ++i) k = k * 2000003 + (c[i] + 1000000);
    return k;
  };
  for (std::size_t i = 0; i < pts.size(); ++i) cells[keyOf(cellOf(pts[i]))].push_back(i);
  double worst = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto c = cellOf(pts[i]);
    for (int o = 0; o < (D == 3 ? 27 : 9); ++o) {
      auto n = c;
      for (int k = 0, r = o; k < D; ++k, r /= 3) n[k] += r % 3 - 1;
      auto it = cells.find(keyOf(n));
      if (it == cells.end()) continue;
      for (std::size_t j : it->second)
        if (j > i) worst = std::min(worst, distance(pts[i], pts[j]) / std::min(g[i], g[j]));
    }
  }
  return worst;
}

/// Distance from x to the nearest point (brute force).
template <int D>
double nearestDistance(const std::vector<Vec<D>>& pts, const Vec<D>& x) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : pts) best = std::min(best, squaredNorm(p - x));
  return std::sqrt(best);
}

template <int D>
Vec<D> uniformIn(const AABB<D>& box, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Vec<D> x;
  for (int i = 0; i < D; ++i) x[i] = box.lo[i] + u(rng) * (box.hi[i] - box.lo[i]);
  return x;
}

}  // namespace wellspaced::test
