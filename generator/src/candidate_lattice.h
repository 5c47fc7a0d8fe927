/// @file candidate_lattice.h
/// @brief The candidates of a filter tile of one g whose leaves have one level: a lattice of
///        cells that hold one candidate at most, and the strike-out of the candidates a seed
///        conflicts with, in float lanes that leave to the exact test only what they cannot
///        decide (TileFilter::filterLattice).
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "seed_index.h"
#include "wellspaced/generator/generate_points.h"

namespace wellspaced {

template <int D>
class CandidateLattice {
 public:
  /// The longest reach strikeOut takes (its scans cover (2 reach + 1)^D cells).
  static constexpr int kMaxReach = 3;

  /// A candidate k cells away along an axis is more than (k - 1) cells away, so none beyond
  /// R = floor(m / cell) + 1 cells is closer than m (a millionth of a cell of slack for the
  /// rounding of a point's cell).
  /// @param m a conflict radius (length units)
  /// @param inverseCell 1 / the cells' side (as reset computes it)
  static int reachOf(double m, double inverseCell) { return int(m * inverseCell + 1e-6) + 1; }

  /// @brief Lay out side^D empty cells (axis 0 fastest) for candidates of spacing g.
  /// @param lo the lattice's lower corner
  /// @param cell the cells' side (length units)
  /// @param side cells per axis
  /// @param g the candidates' spacing (length units): a seed's conflict radius is at most g
  /// @throw std::invalid_argument if reachOf(g) exceeds kMaxReach
  void reset(const Vec<D>& lo, double cell, int side, double g) {
    lo_ = lo;
    inverseCell_ = 1 / cell;
    side_ = side;
    g_ = g;
    const int reach = reachOf(g, inverseCell_);
    if (reach > kMaxReach)
      throw std::invalid_argument("lattice strike: expected a reach in [0, " + std::to_string(kMaxReach) +
                                  "] cells, got " + std::to_string(reach));
    std::size_t cells = 1;
    for (int k = 0; k < D; ++k) {
      stride_[k] = cells;
      cells *= std::size_t(side);
    }
    // kLanesMax - 1 cells of padding: a row's last lanes may read past the last cell.
    live_.assign(cells + kLanesMax - 1, 0);
    for (auto& axis : units_) axis.resize(cells + kLanesMax - 1);
    index_.resize(cells);
  }

  /// @brief Put a candidate in a cell (which must be empty): live until a seed strikes it out.
  /// @param cell its index (sum over the axes of its coordinate times stride(k))
  /// @param x the candidate, in the cell
  /// @param index its index in the candidates that strikeOut is given
  void place(std::uint32_t cell, const Vec<D>& x, std::uint32_t index) {
    live_[cell] = 1;
    for (int k = 0; k < D; ++k) units_[k][cell] = float((x[k] - lo_[k]) * inverseCell_);
    index_[cell] = index;
  }

  /// Whether the cell holds a candidate that no seed has struck out.
  bool live(std::uint32_t cell) const { return live_[cell] != 0; }
  std::size_t stride(int axis) const { return stride_[std::size_t(axis)]; }

  /// The row kernels of strikeOut.
  enum class Lanes {
    Sse4,  ///< 4 float lanes (SSE, part of x86-64): rows of more than 4 cells take two groups
    Avx8,  ///< 8 float lanes (AVX2, where the processor has it): a row in one group
  };
  /// The widest row kernel this processor runs.
  static Lanes widestLanes() {
    static const Lanes widest = __builtin_cpu_supports("avx2") ? Lanes::Avx8 : Lanes::Sse4;
    return widest;
  }

  /// @brief Strike out the live candidates p that conflict with a seed:
  /// conflictDistance2(seed.x, p) < conflictRadius2(seed.g, g), in the cells within the reach of
  /// min(seed.g, g). The same answers as that test to the bit, whatever the kernel: the float
  /// lanes decide only where their error bound allows, and leave the rest to it (measured on the
  /// 10^6 cube: 4 lanes in 10^5).
  /// @param seed the seed (length units; anywhere, also outside the lattice)
  /// @param candidates the candidates, by the index each was placed with
  /// @param lanes the row kernel (widestLanes(); the others only to compare)
  void strikeOut(const SpacedPoint<D>& seed, const SpacedPoint<D>* candidates, Lanes lanes = widestLanes()) {
    Strike strike{seed.x, conflictRadius2(seed.g, g_), candidates};
    if (!rowsInReach(strike, reachOf(std::min(seed.g, g_), inverseCell_))) return;
    if (lanes == Lanes::Avx8)
      strikeRowsAvx8(strike);
    else
      strikeRowsSse4(strike);
  }

 private:
  static constexpr int kRowsMax = (2 * kMaxReach + 1) * (D == 3 ? 2 * kMaxReach + 1 : 1);
  /// What the row kernels need of one seed's strike.
  struct Strike {
    Strike(const Vec<D>& seed, double radius2, const SpacedPoint<D>* all) : s(seed), m2(radius2), candidates(all) {}
    const Vec<D>& s;
    double m2;
    const SpacedPoint<D>* candidates;
    std::array<float, D> t{};     ///< s in cells from lo_
    float surelyBelow = 0;        ///< a lane's squared distance (cells²) below this conflicts
    float maybeBelow = 0;         ///< below this (and not below surelyBelow), the exact test decides
    int cells = 0;                ///< per row (along axis 0), at most 2 kMaxReach + 1
    int rows = 0;
    std::array<std::uint32_t, kRowsMax> rowStart;    ///< the rows' first cells
  };

  /// @brief The rows (along axis 0) of the cells within reach of strike.s that may hold a
  /// conflict, and the float lanes' thresholds. False if there is none.
  bool rowsInReach(Strike& strike, int reach) const {
    std::array<int, D> lo, hi;
    std::array<double, D> t;
    // Per axis but the rows' one, the squared distance (cells²) from s to each cell's slab, less
    // a millionth of a cell.
    std::array<std::array<double, 2 * kMaxReach + 1>, D> gap2;
    double farthest = 0;
    for (int k = 0; k < D; ++k) {
      t[k] = (strike.s[k] - lo_[k]) * inverseCell_;
      int c = int(t[k]);
      c -= t[k] < double(c);  // floor
      lo[k] = std::max(0, c - reach);
      hi[k] = std::min(side_ - 1, c + reach);
      if (lo[k] > hi[k]) return false;
      if (k > 0)
        for (int i = lo[k]; i <= hi[k]; ++i) {
          // maxsd, not a branch (whether the gap is positive is unpredictable near s's cell).
          const __m128d below = _mm_set_sd(double(i) - t[k]), above = _mm_set_sd(t[k] - double(i + 1));
          const double gap = _mm_cvtsd_f64(
              _mm_max_sd(_mm_sub_sd(_mm_max_sd(below, above), _mm_set_sd(1e-6)), _mm_setzero_pd()));
          gap2[k][std::size_t(i - lo[k])] = gap * gap;
        }
      farthest = std::max(farthest, std::abs(t[k]));
      strike.t[std::size_t(k)] = float(t[k]);
    }
    const double m2Cells = strike.m2 * inverseCell_ * inverseCell_;
    // The float lanes' error (cells², u = 2^-24). Coordinates (of s and of the cells in reach)
    // are below S in magnitude and round to float within u S; their differences, below
    // W = reach + 1 in the scan, come out within E = u (2 S + W) of the exact ones, their squares
    // within 2 W E + E^2, and the sum of D products within (D + 1) u of D (W + E)^2. Four times
    // that (which also covers rounding the thresholds to float), plus the double test's own
    // rounding (relative 2^-50 at most), is the band left to the exact test.
    const double S = farthest + reach + 2, W = reach + 1, u = 0x1p-24, E = u * (2 * S + W);
    const double tolerance =
        4 * (D * (2 * W * E + E * E) + (D + 1) * u * D * (W + E) * (W + E)) + 0x1p-40 * (S * S + m2Cells);
    strike.surelyBelow = float(m2Cells - tolerance);
    strike.maybeBelow = float(m2Cells + tolerance);
    strike.cells = hi[0] - lo[0] + 1;
    // The rows whose cells may lie closer than m (counted without a branch: unpredictable).
    auto keepRow = [&](double rowGap2, std::size_t start) {
      strike.rowStart[std::size_t(strike.rows)] = std::uint32_t(start);
      strike.rows += rowGap2 < m2Cells;
    };
    if constexpr (D == 2) {
      for (int c1 = lo[1]; c1 <= hi[1]; ++c1)
        keepRow(gap2[1][std::size_t(c1 - lo[1])], std::size_t(lo[0]) + stride_[1] * std::size_t(c1));
    } else {
      for (int c2 = lo[2]; c2 <= hi[2]; ++c2) {
        const double gap2Plane = gap2[2][std::size_t(c2 - lo[2])];
        const std::size_t plane = std::size_t(lo[0]) + stride_[2] * std::size_t(c2);
        for (int c1 = lo[1]; c1 <= hi[1]; ++c1)
          keepRow(gap2Plane + gap2[1][std::size_t(c1 - lo[1])], plane + stride_[1] * std::size_t(c1));
      }
    }
    return strike.rows > 0;
  }

  /// The lanes (a bit each, from `at`) that the exact test decides.
  [[gnu::always_inline]] void decideExactly(const Strike& strike, std::size_t at, int maybe) {
    for (; maybe != 0; maybe &= maybe - 1) {
      const std::size_t cell = at + std::size_t(__builtin_ctz(unsigned(maybe)));
      if (live_[cell] && conflictDistance2(strike.s, strike.candidates[index_[cell]].x) < strike.m2) live_[cell] = 0;
    }
  }

  /// 4 cells at a time, the lanes past the row's end masked (groups that overlapped instead
  /// would stall on reading the flags the group before has just written).
  void strikeRowsSse4(const Strike& strike) {
    __m128 seed[D];
    for (int k = 0; k < D; ++k) seed[k] = _mm_set1_ps(strike.t[std::size_t(k)]);
    const __m128 surelyBelow = _mm_set1_ps(strike.surelyBelow), maybeBelow = _mm_set1_ps(strike.maybeBelow);
    for (int r = 0; r < strike.rows; ++r)
      for (int first = 0; first < strike.cells; first += 4) {
        const std::size_t at = std::size_t(strike.rowStart[std::size_t(r)]) + std::size_t(first);
        const int lanes = strike.cells - first >= 4 ? 0xf : (1 << (strike.cells - first)) - 1;
        __m128 d2 = _mm_setzero_ps();
        for (int k = 0; k < D; ++k) {
          const __m128 d = _mm_sub_ps(seed[k], _mm_loadu_ps(units_[k].data() + at));
          d2 = _mm_add_ps(d2, _mm_mul_ps(d, d));
        }
        const int surely = _mm_movemask_ps(_mm_cmplt_ps(d2, surelyBelow)) & lanes;
        const int maybe = _mm_movemask_ps(_mm_cmplt_ps(d2, maybeBelow)) & lanes & ~surely;
        std::uint32_t four;
        std::memcpy(&four, live_.data() + at, sizeof four);
        four &= std::uint32_t(kKeep[std::size_t(surely)]);
        std::memcpy(live_.data() + at, &four, sizeof four);
        decideExactly(strike, at, maybe);
      }
  }

  /// A row (at most 2 kMaxReach + 1 = 7 cells) in one group of 8 lanes.
  [[gnu::target("avx2")]] void strikeRowsAvx8(const Strike& strike) {
    __m256 seed[D];
    for (int k = 0; k < D; ++k) seed[k] = _mm256_set1_ps(strike.t[std::size_t(k)]);
    const __m256 surelyBelow = _mm256_set1_ps(strike.surelyBelow), maybeBelow = _mm256_set1_ps(strike.maybeBelow);
    const int lanes = (1 << strike.cells) - 1;
    for (int r = 0; r < strike.rows; ++r) {
      const std::size_t at = strike.rowStart[std::size_t(r)];
      __m256 d2 = _mm256_setzero_ps();
      for (int k = 0; k < D; ++k) {
        const __m256 d = _mm256_sub_ps(seed[k], _mm256_loadu_ps(units_[k].data() + at));
        d2 = _mm256_add_ps(d2, _mm256_mul_ps(d, d));
      }
      const int surely = _mm256_movemask_ps(_mm256_cmp_ps(d2, surelyBelow, _CMP_LT_OQ)) & lanes;
      const int maybe = _mm256_movemask_ps(_mm256_cmp_ps(d2, maybeBelow, _CMP_LT_OQ)) & lanes & ~surely;
      std::uint64_t eight;
      std::memcpy(&eight, live_.data() + at, sizeof eight);
      eight &= kKeep[std::size_t(surely)];
      std::memcpy(live_.data() + at, &eight, sizeof eight);
      decideExactly(strike, at, maybe);
    }
  }

  static constexpr int kLanesMax = 8;
  /// Per mask of struck lanes: the bytes that keep the other lanes' live flags.
  static constexpr std::array<std::uint64_t, 256> kKeep = [] {
    std::array<std::uint64_t, 256> keep{};
    for (int mask = 0; mask < 256; ++mask)
      for (int lane = 0; lane < kLanesMax; ++lane)
        if (!(mask >> lane & 1)) keep[std::size_t(mask)] |= std::uint64_t{0xff} << (8 * lane);
    return keep;
  }();

  Vec<D> lo_{};
  double inverseCell_ = 1;
  int side_ = 0;
  double g_ = 0;                                ///< the candidates' spacing
  std::array<std::size_t, D> stride_{};
  std::vector<std::uint8_t> live_;              ///< per cell: 1 while it holds a candidate not struck out
  std::array<std::vector<float>, D> units_;     ///< per cell: its candidate in cells from lo_
  std::vector<std::uint32_t> index_;            ///< per cell: its candidate's index
};

}  // namespace wellspaced
