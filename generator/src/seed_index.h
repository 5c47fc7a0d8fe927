/// @file seed_index.h
/// @brief The conflict searches of the filters: LocalSeedIndex (seeds hashed in a grid per tree
///        level, for the boundary passes) and TileSeedGrid (the seeds near one tile of the
///        interior filter, in dense grids of cells of side g, a few seeds in place each).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "flat_hash_map.h"
#include "wellspaced/csg/vec.h"
#include "wellspaced/generator/generate_points.h"
#include "wellspaced/generator/morton.h"

namespace wellspaced {

/// The conflict of the filter: the seed s and a point p of spacing g are closer than min(g, s.g),
/// i.e. conflictDistance2(s.x, p) < conflictRadius2(s.g, g). Every test of it is made of these
/// two, so that all give the same answer to the bit.
template <int D>
[[gnu::always_inline]] inline double conflictDistance2(const Vec<D>& seed, const Vec<D>& p) {
  double d2 = 0;
  for (int a = 0; a < D; ++a) {
    const double d = seed[a] - p[a];
    d2 += d * d;
  }
  return d2;
}
[[gnu::always_inline]] inline double conflictRadius2(double seedG, double g) {
  const double m = seedG < g ? seedG : g;
  return m * m;
}
template <int D>
[[gnu::always_inline]] inline bool inConflict(const SpacedPoint<D>& s, const Vec<D>& p, double g) {
  return conflictDistance2(s.x, p) < conflictRadius2(s.g, g);
}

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
  [[gnu::always_inline]] bool conflicts(const Vec<D>& p, double g) const {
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
      if (conflictDistance2(points_[id], p) < conflictRadius2(spacing_[id], g)) return true;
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

/// The class of a spacing g under gTop: floor(log2(gTop / g)) clamped to [0, classes - 1], from
/// the exponent bits (class k holds g in (gTop 2^-(k+1), gTop 2^-k]).
inline int spacingClass(double gTop, double g, int classes) {
  const double ratio = gTop / g;
  std::uint64_t bits;
  std::memcpy(&bits, &ratio, sizeof bits);
  return std::clamp(int((bits >> 52) & 0x7ff) - 1023, 0, classes - 1);
}

/// The seeds that can conflict with the candidates of one filter tile (its accepted ones and its
/// neighbours'), by spacing class: class k holds the seeds with gTop 2^-(k+1) < g <= gTop 2^-k
/// (class 0 also larger g, the last class also smaller), in a dense grid of cells of side
/// gTop 2^-k (1 + 1e-9) (coarser if that would make more than 4 cells per announced point) over
/// the box announced for the class, plus a margin of one cell. A cell keeps its first kInline
/// seeds in place and any further ones in a list. A query visits the cells within
/// min(g, largest g of the class) of p, at most 3^D, in the order of their distance from the
/// part of its own cell that holds p (one of 2^D orthants), and stops at the first conflict:
/// the cells nearest p, where a conflicting seed most likely is, come first.
/// Exact: cell ranges are monotone in the coordinates and widened by a relative 1e-12 and by the
/// rounding of the coordinates; queries may come from anywhere (beyond the margin they clamp),
/// seeds must lie in the box announced for their class (insert() checks).
/// Per tile: reset(), announce() every point that may be inserted, layOut(), then insert() and
/// conflicts(). The memory is kept from tile to tile.
template <int D>
class TileSeedGrid {
 public:
  /// Forget all seeds and announcements.
  /// @param gTop the largest g of the queries (length units, > 0): the classes are fractions of it
  void reset(double gTop) {
    gTop_ = gTop;
    for (int k = 0; k < kClasses; ++k) {
      announced_[k] = AABB<D>{};
      counts_[k] = 0;
    }
    for (const std::size_t cell : occupied_) {
      cells_[cell].count = 0;
      cells_[cell].seeds[0].g = 0;
    }
    occupied_.clear();
    extra_.clear();
    active_.clear();
  }

  /// count points with g in [gLo, gHi] may be inserted in box (count sizes the grids).
  void announce(const AABB<D>& box, double gLo, double gHi, std::size_t count) {
    const int first = classOf(gHi), last = classOf(gLo);
    for (int k = first; k <= last; ++k) announced_[k].extend(box);
    counts_[first] += count;
  }

  /// Lay the classes' grids out over their announced boxes (before the first insert).
  void layOut() {
    std::size_t cells = 0;
    for (int k = 0; k < kClasses; ++k) {
      Grid& grid = grids_[k];
      grid.maxG = 0;
      grid.seedBox = AABB<D>{};
      grid.cells = 0;
      if (announced_[k].empty()) continue;
      // A hair above the class's largest g, so that widened queries still reach one cell only;
      // coarser where the box would have more than a few cells per point (the cells then hold
      // more seeds, in their lists).
      double side = std::ldexp(gTop_, -k) * (1 + 1e-9);
      const double budget = std::max(4096.0, 4.0 * double(counts_[k]));
      while (true) {
        double cells = 1;
        for (int a = 0; a < D; ++a)
          cells *= std::min((announced_[k].hi[a] - announced_[k].lo[a]) / side, kMaxCellsPerAxis) + 2 * kMargin + 1;
        if (cells <= budget) break;
        side *= 1.25;
      }
      grid.inverseSide = 1 / side;
      grid.twiceInverseSide = 2 / side;
      grid.twiceOrigin = Vec<D>{};
      grid.firstCell = cells;
      grid.cells = 1;
      double magnitude = 0;
      for (int a = 0; a < D; ++a) {
        grid.origin[a] = announced_[k].lo[a] - kMargin * side;
        grid.twiceOrigin[a] = grid.origin[a] * grid.twiceInverseSide;
        const double span = (announced_[k].hi[a] - announced_[k].lo[a]) * grid.inverseSide;
        grid.size[a] = std::uint32_t(std::min(span, kMaxCellsPerAxis)) + 2 * kMargin + 1;
        grid.twiceUpper[a] = 2 * double(grid.size[a] - kMargin);
        grid.cells *= grid.size[a];
        magnitude = std::max({magnitude, std::abs(announced_[k].lo[a]), std::abs(announced_[k].hi[a])});
      }
      grid.slack = 1e-13 * magnitude;
      grid.cachedReach.fill(-1);
      for (int o = 0; o < kOrthants; ++o) {
        const auto& order = visitOrder()[o];
        for (std::size_t e = 0; e < order.size(); ++e) {
          std::ptrdiff_t offset = order[e].step[D - 1];
          for (int a = D - 2; a >= 0; --a) offset = offset * std::ptrdiff_t(grid.size[a]) + order[e].step[a];
          grid.offsets[o][e] = offset;
        }
      }
      cells += grid.cells;
    }
    // Every cell is empty between tiles, so growing only adds empty ones.
    if (cells > cells_.size()) cells_.resize(cells);
  }

  void insert(const Vec<D>& q, double g) {
    const int k = classOf(g);
    Grid& grid = grids_[k];
    std::array<std::uint32_t, D> c;
    for (int a = 0; a < D; ++a) {
      const double t = (q[a] - grid.origin[a]) * grid.inverseSide;
      // The margin absorbs rounding; a seed beyond it would be looked for in the wrong cell.
      if (!(t >= 0.5 && t < double(grid.size[a]) - 0.5))
        throw std::logic_error("TileSeedGrid: a seed outside the box announced for its spacing");
      c[a] = std::uint32_t(t);
    }
    if (grid.maxG == 0) active_.push_back(k);
    grid.maxG = std::max(grid.maxG, g);
    grid.seedBox.extend(q);
    const std::size_t index = grid.firstCell + grid.index(c);
    Cell& cell = cells_[index];
    if (cell.count == 0) occupied_.push_back(index);
    if (cell.count < kInline) {
      cell.seeds[cell.count] = {q, g};
    } else {
      extra_.push_back({{q, g}, cell.count == kInline ? kNone : cell.more});
      cell.more = std::uint32_t(extra_.size() - 1);
    }
    ++cell.count;
  }

  /// Announce these seeds, lay the grids out (with what was announced before) and insert them.
  void layOutWith(const std::vector<SpacedPoint<D>>& seeds) {
    for (const SpacedPoint<D>& s : seeds) announce(AABB<D>{s.x, s.x}, s.g, s.g, 1);
    layOut();
    for (const SpacedPoint<D>& s : seeds) insert(s.x, s.g);
  }

  /// Whether some seed q has ||p - q|| < min(g, g(q)).
  [[gnu::always_inline]] bool conflicts(const Vec<D>& p, double g) const {
    return visitNear(p, g, [&](const SpacedPoint<D>& q) { return inConflict(q, p, g); });
  }

  /// @brief The seeds q with ||p - q|| < min(g, g(q)), up to most of them.
  /// @param[out] found the first min(count, most) of them (most slots)
  /// @return how many: 0 to most, or most + 1 for more (the visit stops there)
  int collectConflicts(const Vec<D>& p, double g, SpacedPoint<D>* found, int most) const {
    int count = 0;
    visitNear(p, g, [&](const SpacedPoint<D>& q) {
      if (!inConflict(q, p, g)) return false;
      if (count < most) found[count] = q;
      return ++count > most;
    });
    return count;
  }

 private:
  static constexpr int kClasses = 40;
  static constexpr int kOrthants = 1 << D;
  /// Cells beyond the announced box on every side: a query reaches at most one cell, as its g
  /// is at most gTop.
  static constexpr std::uint32_t kMargin = 1;
  static constexpr int kSteps = D == 3 ? 27 : 9;  ///< the cells within kMargin of a cell
  /// Seeds kept in a cell's place: cells of side g hold 0.59 seeds of a maximal set of equal g on
  /// average, rarely more than 2 (measured: 2 is 1.04x faster than 4, and half the memory).
  static constexpr std::uint32_t kInline = 2;
  static constexpr double kMaxCellsPerAxis = double(std::uint32_t{1} << 20);
  static constexpr std::uint32_t kNone = 0xffffffffu;

  /// A cell near the query's own cell: its offset, and its smallest distance (in cells) from the
  /// query's orthant of the own cell.
  struct Step {
    std::array<int, D> step;
    double distance;
  };
  /// Per orthant, the cells within kMargin of the own cell, nearest first.
  static const std::array<std::array<Step, kSteps>, kOrthants>& visitOrder() {
    static const std::array<std::array<Step, kSteps>, kOrthants> orders = [] {
      std::array<std::array<Step, kSteps>, kOrthants> result;
      for (int o = 0; o < kOrthants; ++o) {
        std::array<std::pair<double, Step>, kSteps> steps;  // (centre distance for ties, step)
        for (int n = 0; n < kSteps; ++n) {
          Step s{};
          double gap2 = 0, centre2 = 0;
          for (int a = 0, rest = n; a < D; ++a, rest /= 3) {
            s.step[a] = rest % 3 - 1;
            const double lo = 0.5 * ((o >> a) & 1), hi = lo + 0.5;  // the orthant along axis a
            const double gap = std::max({double(s.step[a]) - hi, lo - double(s.step[a] + 1), 0.0});
            gap2 += gap * gap;
            const double centre = s.step[a] + 0.5 - (lo + 0.25);
            centre2 += centre * centre;
          }
          s.distance = std::sqrt(gap2);
          steps[n] = {centre2, s};
        }
        std::sort(steps.begin(), steps.end(), [](const auto& x, const auto& y) {
          return x.second.distance != y.second.distance ? x.second.distance < y.second.distance : x.first < y.first;
        });
        for (int n = 0; n < kSteps; ++n) result[o][n] = steps[n].second;
      }
      return result;
    }();
    return orders;
  }

  struct Cell {
    std::uint32_t count = 0;    ///< seeds in the cell (the first kInline in place)
    std::uint32_t more = kNone; ///< the others: a list in extra_
    std::array<SpacedPoint<D>, kInline> seeds{};  ///< seeds[0].g == 0: the cell is empty
  };
  struct Extra {
    SpacedPoint<D> seed;
    std::uint32_t next;
  };
  struct Grid {
    Vec<D> origin;  ///< lower corner of the cells (the announced box minus the margin)
    double inverseSide = 1, twiceInverseSide = 2;
    Vec<D> twiceOrigin;                    ///< origin * twiceInverseSide
    std::array<std::uint32_t, D> size{};
    std::array<double, D> twiceUpper{};    ///< 2 (size - kMargin)
    std::size_t firstCell = 0, cells = 0;  ///< cells == 0: not laid out
    double slack = 0;                      ///< absolute widening for the rounding of coordinates this large
    double maxG = 0;                       ///< largest inserted g; 0: no seed yet
    AABB<D> seedBox;                       ///< of the inserted seeds
    std::array<std::array<std::ptrdiff_t, kSteps>, kOrthants> offsets;  ///< visitOrder() as index offsets
    mutable std::array<double, kOrthants> cachedReach{};                ///< the last visits() question...
    mutable std::array<std::size_t, kOrthants> cachedVisits{};          ///< ...and its answer

    /// How many cells of the orthant's order are nearer than reach (queries mostly repeat it).
    std::size_t visits(int orthant, double reach) const {
      if (reach != cachedReach[orthant]) {
        const auto& order = visitOrder()[orthant];
        cachedReach[orthant] = reach;
        cachedVisits[orthant] = std::size_t(
            std::partition_point(order.begin(), order.end(), [&](const Step& s) { return s.distance < reach; }) -
            order.begin());
      }
      return cachedVisits[orthant];
    }
    std::uint32_t clampedCell(int axis, double t) const {
      return std::uint32_t(std::min(std::max(t, 0.0), double(size[axis] - 1)));
    }
    std::size_t index(const std::array<std::uint32_t, D>& c) const {
      std::size_t i = c[D - 1];
      for (int a = D - 2; a >= 0; --a) i = i * size[a] + c[a];
      return i;
    }
  };

  /// visit(q) for seeds q that may conflict with (p, g) (every one that does, and empty slots
  /// of g = 0), class by class, until it returns true; returns whether it did.
  template <class Visit>
  [[gnu::always_inline]] bool visitNear(const Vec<D>& p, double g, const Visit& visit) const {
    if (active_.size() == 1) return classVisit(grids_[active_[0]], p, g, visit);
    for (const int k : active_) {
      const Grid& grid = grids_[k];
      const double r = std::min(g, grid.maxG);
      bool far = false;  // skip the classes far from p
      for (int a = 0; a < D; ++a) far = far || p[a] + r < grid.seedBox.lo[a] || p[a] - r > grid.seedBox.hi[a];
      if (!far && classVisit(grid, p, g, visit)) return true;
    }
    return false;
  }

  // Inlined into the filter's loop: the call would cost a tenth of a query.
  template <class Visit>
  [[gnu::always_inline]] bool classVisit(const Grid& grid, const Vec<D>& p, double g, const Visit& visit) const {
    const double reach = (std::min(g, grid.maxG) * (1 + 1e-12) + grid.slack) * grid.inverseSide;  // in cells
    // Twice the coordinates in cells: the integer part's low bit is the orthant.
    std::array<double, D> t2;
    bool inside = reach <= kMargin;
    for (int a = 0; a < D; ++a) {
      t2[a] = p[a] * grid.twiceInverseSide - grid.twiceOrigin[a];
      inside = inside && t2[a] >= 2 * kMargin && t2[a] < grid.twiceUpper[a];
    }
    if (!inside) return boxVisit(grid, t2, reach, visit);
    std::size_t index = 0;
    int orthant = 0;
    for (int a = D - 1; a >= 0; --a) {
      const std::uint32_t half = std::uint32_t(t2[a]);
      index = index * grid.size[a] + (half >> 1);
      orthant |= int(half & 1) << a;
    }
    const Cell* own = cells_.data() + grid.firstCell + index;
    const std::ptrdiff_t* offsets = grid.offsets[orthant].data();
    for (std::size_t e = 0, n = grid.visits(orthant, reach); e < n; ++e) {
      const Cell& cell = own[offsets[e]];
      if (cellVisit(cell, visit)) return true;
    }
    return false;
  }
  template <class Visit>
  bool cellVisit(const Cell& cell, const Visit& visit) const {
    // The first seed's slot is visited even when empty (g = 0 never conflicts): most cells hold
    // none or one, and a branch on that would be mispredicted half of the time.
    if (visit(cell.seeds[0])) return true;
    if (cell.count <= 1) return false;
    const std::uint32_t inPlace = std::min(cell.count, kInline);
    for (std::uint32_t i = 1; i < inPlace; ++i)
      if (visit(cell.seeds[i])) return true;
    if (cell.count > kInline)
      for (std::uint32_t id = cell.more; id != kNone; id = extra_[id].next)
        if (visit(extra_[id].seed)) return true;
    return false;
  }
  /// The query near or beyond the grid's border: every cell of the box within reach, clamped.
  template <class Visit>
  bool boxVisit(const Grid& grid, const std::array<double, D>& t2, double reach, const Visit& visit) const {
    std::array<std::uint32_t, D> lo, hi, c;
    for (int a = 0; a < D; ++a) {
      lo[a] = grid.clampedCell(a, 0.5 * t2[a] - reach);
      hi[a] = grid.clampedCell(a, 0.5 * t2[a] + reach);
    }
    c = lo;
    while (true) {
      if (cellVisit(cells_[grid.firstCell + grid.index(c)], visit)) return true;
      int a = 0;
      for (; a < D && c[a] == hi[a]; ++a) c[a] = lo[a];
      if (a == D) return false;
      ++c[a];
    }
  }

  int classOf(double g) const { return spacingClass(gTop_, g, kClasses); }

  double gTop_ = 1;
  std::array<AABB<D>, kClasses> announced_;
  std::array<std::size_t, kClasses> counts_{};  ///< announced points, by their largest class
  std::array<Grid, kClasses> grids_;
  std::vector<int> active_;            ///< classes holding seeds
  std::vector<Cell> cells_;            ///< every class's cells
  std::vector<Extra> extra_;
  std::vector<std::size_t> occupied_;  ///< cells with a seed (emptied by reset())
};

}  // namespace wellspaced
