/// @file seed_index.h
/// @brief The conflict search of the filter: accepted seeds hashed in a grid per tree level.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "flat_hash_map.h"
#include "wellspaced/csg/vec.h"
#include "wellspaced/generator/morton.h"

namespace wellspaced {

/// Accepted seeds (near one tile, or on the boundary), hashed in a grid per tree level: a seed q lives at the level whose
/// cell side c satisfies c >= g(q) > c/2, so a conflict with q (closer than g(q) <= c) can only
/// come from the cells within one side c of the query. Exact: every non-empty level is searched.
template <int D>
class LocalSeedIndex {
 public:
  LocalSeedIndex(const Vec<D>& origin, double rootSide) : origin_(origin), rootSide_(rootSide) {}

  void insert(const Vec<D>& q, double g) {
    int level = levelFor(g);
    const std::uint64_t key = cellKey(level, cellOf(q, level));
    const std::uint32_t id = std::uint32_t(points_.size());
    points_.push_back(q);
    spacing_.push_back(g);
    next_.push_back(heads_.put(key, id));
    minLevel_ = std::min(minLevel_, level);
    maxLevel_ = std::max(maxLevel_, level);
  }

  /// Whether some seed q has ||p - q|| < min(g, g(q)).
  bool conflicts(const Vec<D>& p, double g) const {
    for (int level = minLevel_; level <= maxLevel_; ++level) {
      const double side = cellSide(level);
      const double r = std::min(g, side);
      const long last = (long(1) << level) - 1;
      std::array<long, D> lo, hi;
      ICoord<D> own;
      bool empty = false;
      for (int i = 0; i < D; ++i) {
        const double t = p[i] - origin_[i];
        lo[i] = std::max(0L, long(std::floor((t - r) / side)));
        hi[i] = std::min(last, long(std::floor((t + r) / side)));
        own[i] = std::uint32_t(std::clamp(long(std::floor(t / side)), lo[i], hi[i]));
        empty = empty || lo[i] > hi[i];
      }
      if (empty) continue;
      // The cell holding p first: most rejected candidates conflict with a seed there.
      if (cellConflicts(level, own, p, g)) return true;
      ICoord<D> c;
      for (int i = 0; i < D; ++i) c[i] = std::uint32_t(lo[i]);
      while (true) {
        if (c != own && cellConflicts(level, c, p, g)) return true;
        int i = 0;
        for (; i < D; ++i) {
          if (long(c[i]) < hi[i]) {
            ++c[i];
            break;
          }
          c[i] = std::uint32_t(lo[i]);
        }
        if (i == D) break;
      }
    }
    return false;
  }

 private:
  static constexpr std::uint32_t kNone = FlatHashMap::kAbsent;
  bool cellConflicts(int level, const ICoord<D>& c, const Vec<D>& p, double g) const {
    for (std::uint32_t id = heads_.find(cellKey(level, c)); id != kNone; id = next_[id]) {
      const double m = std::min(g, spacing_[id]);
      if (squaredNorm(p - points_[id]) < m * m) return true;
    }
    return false;
  }
  // Cells of levels up to 19 have coordinates below 2^19, so (level + 1, coordinates) packs into
  // 62 bits. A seed whose g is below the level-19 side still sits in a cell no smaller than g.
  static constexpr int kMaxIndexLevel = 19;
  static std::uint64_t cellKey(int level, const ICoord<D>& c) {
    std::uint64_t key = std::uint64_t(level + 1) << 57;
    for (int i = 0; i < D; ++i) key |= std::uint64_t(c[i]) << (19 * i);
    return key;
  }
  double cellSide(int level) const { return rootSide_ / double(std::uint64_t{1} << level); }
  int levelFor(double g) const {
    int level = int(std::floor(std::log2(rootSide_ / g)));
    level = std::clamp(level, 0, kMaxIndexLevel);
    while (level > 0 && cellSide(level) < g) --level;
    while (level < kMaxIndexLevel && cellSide(level + 1) >= g) ++level;
    return level;
  }
  ICoord<D> cellOf(const Vec<D>& q, int level) const {
    const double side = cellSide(level);
    const long last = (long(1) << level) - 1;
    ICoord<D> c;
    for (int i = 0; i < D; ++i)
      c[i] = std::uint32_t(std::clamp(long(std::floor((q[i] - origin_[i]) / side)), 0L, last));
    return c;
  }

  Vec<D> origin_;
  double rootSide_;
  std::vector<Vec<D>> points_;
  std::vector<double> spacing_;
  std::vector<std::uint32_t> next_;
  FlatHashMap heads_;  ///< cell key -> newest seed in the cell (a list through next_)
  int minLevel_ = kMaxIndexLevel + 1;
  int maxLevel_ = -1;
};

}  // namespace wellspaced
