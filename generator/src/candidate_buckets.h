/// @file candidate_buckets.h
/// @brief The candidates of a filter tile where g varies, in buckets of a grid per class of g,
///        and the strike-out of the candidates a seed conflicts with (TileFilter::filterGraded):
///        the graded tiles' counterpart of candidate_lattice.h.
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "seed_index.h"
#include "wellspaced/generator/generate_points.h"

namespace wellspaced {

/// @brief A graded tile's candidates by class of g (class k: g in (gTop 2^-(k+1), gTop 2^-k]),
/// each class in a grid of buckets (an eighth of its largest g along axis 0, the whole of it
/// along the others), a bucket's candidates contiguous and a row of buckets along axis 0 too. A
/// seed strikes out the candidates it conflicts with by scanning, in each class near it, the
/// rows of buckets within min(seed.g, the class's largest g) of it. Each candidate counts its
/// strikes (up to 3), keeps the id of its first striker (and on request its second) and whether
/// a strike was deep: a candidate struck out by one or two seeds alone, deep in neither's disk,
/// may be moved out of their disks (TileFilter's gap filling).
template <int D>
class CandidateBuckets {
 public:
  /// The strike kernels: the same answers to the bit, 1, 4 or 8 candidates at a time.
  enum class Lanes {
    Scalar,  ///< strikeScalar, on any processor
    Avx2,    ///< strikeAvx2: 4 double lanes (AVX2)
    Avx512,  ///< strikeAvx512: 8 double lanes (AVX-512F and VL, BMI2)
  };
  /// Whether this processor runs the kernel.
  static bool runs(Lanes lanes) {
    static const bool avx2 = __builtin_cpu_supports("avx2");
    static const bool avx512 =
        __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("bmi2");
    return lanes == Lanes::Scalar || (lanes == Lanes::Avx2 && avx2) || (lanes == Lanes::Avx512 && avx512);
  }
  /// The widest kernel this processor runs.
  static Lanes widestLanes() {
    return runs(Lanes::Avx512) ? Lanes::Avx512 : runs(Lanes::Avx2) ? Lanes::Avx2 : Lanes::Scalar;
  }

  /// @brief Lay out n candidates (length units, g > 0), all live.
  /// @param gTop an upper bound of their g
  /// @param secondStrikers whether to keep each candidate's second striker too (secondStrikerAt)
  /// @param deepFraction a strike is deep (deepAt) where the candidate lies within this fraction
  ///        of the conflict distance of the seed
  /// @param lanes the strike kernel (one the processor runs: widestLanes(); the others to compare)
  void reset(const SpacedPoint<D>* candidates, std::size_t n, double gTop, bool secondStrikers, double deepFraction,
             Lanes lanes = widestLanes()) {
    lanes_ = lanes;
    secondStrikers_ = secondStrikers;
    deepShare2_ = deepFraction * deepFraction;
    for (const int k : active_) classes_[std::size_t(k)].gMax = 0;  // gMax 0: no candidate yet
    active_.clear();
    classOf_.resize(n);
    // The class's box and largest g kept in locals while the candidates stay in one class (runs
    // of a leaf mostly do): updating its members made a chain through memory per candidate.
    int current = -1;
    AABB<D> box;
    double gMax = 0;
    const auto keep = [&] {
      if (current < 0) return;
      Class& c = classes_[std::size_t(current)];
      c.box = box;
      c.gMax = gMax;
    };
    for (std::size_t i = 0; i < n; ++i) {
      const int k = spacingClass(gTop, candidates[i].g, kClasses);
      classOf_[i] = std::uint8_t(k);
      if (k != current) {
        keep();
        current = k;
        Class& c = classes_[std::size_t(k)];
        if (c.gMax == 0) {
          active_.push_back(k);
          c.box = AABB<D>{};
        }
        box = c.box;
        gMax = c.gMax;
      }
      box.extend(candidates[i].x);
      gMax = std::max(gMax, candidates[i].g);
    }
    keep();
    std::size_t buckets = 0;
    for (const int k : active_) {
      Class& c = classes_[std::size_t(k)];
      for (int a = 0; a < D; ++a) c.inverseSide[a] = (a == 0 ? kRowBuckets : kCrossBuckets) / c.gMax;
      c.firstBucket = buckets;
      std::size_t cells = 1;
      double magnitude = 0;
      for (int a = 0; a < D; ++a) {
        c.size[a] = std::uint32_t(std::min((c.box.hi[a] - c.box.lo[a]) * c.inverseSide[a], kMaxBucketsPerAxis)) + 1;
        c.stride[a] = cells;
        cells *= c.size[a];
        magnitude = std::max({magnitude, std::abs(c.box.lo[a]), std::abs(c.box.hi[a])});
      }
      c.slack = 1e-13 * magnitude;
      buckets += cells;
    }
    // A counting sort by (class, bucket): bucket b holds the slots [start_[b], start_[b + 1]).
    start_.assign(buckets + 1, 0);
    bucketOf_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Class& c = classes_[classOf_[i]];
      std::size_t b = c.firstBucket;
      for (int a = 0; a < D; ++a) b += std::size_t(cellOf(c, a, candidates[i].x[a])) * c.stride[a];
      bucketOf_[i] = std::uint32_t(b);
      ++start_[b + 1];
    }
    for (std::size_t b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
    for (auto& axis : coordinates_) axis.resize(n);
    spacing_.resize(n);
    slotOf_.resize(n);
    // Seven slots of padding: strikeAvx512's last group of a row reads and writes 8 lanes' strikes
    // (its strikers' store is masked).
    strikes_.assign(n + 7, 0);
    striker_.resize(n);
    if (secondStrikers) secondStriker_.resize(n);
    next_.assign(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t slot = next_[bucketOf_[i]]++;
      for (int a = 0; a < D; ++a) coordinates_[a][slot] = candidates[i].x[a];
      spacing_[slot] = candidates[i].g;
      slotOf_[i] = slot;
    }
  }

  /// The slot of candidate i (an index into reset's candidates): the slots are the candidates'
  /// places in the buckets, and a selection that visits them by slot reads one array less.
  std::uint32_t slotOf(std::uint32_t i) const { return slotOf_[i]; }
  /// The candidate in this slot (a copy of reset's).
  SpacedPoint<D> at(std::uint32_t slot) const {
    SpacedPoint<D> c;
    for (int a = 0; a < D; ++a) c.x[a] = coordinates_[a][slot];
    c.g = spacing_[slot];
    return c;
  }
  /// How many seeds struck out the candidate in this slot: 0, 1, 2 or 3 (3 or more).
  int strikesAt(std::uint32_t slot) const { return strikes_[slot] & kCountBits; }
  /// Whether a strike of the candidate in this slot was deep: conflictDistance2 <
  /// conflictRadius2 * deepFraction^2 (reset's).
  bool deepAt(std::uint32_t slot) const { return strikes_[slot] >> kDeepBit; }
  /// strikesAt and deepAt in one byte: the count in its low two bits, deep in bit kDeepBit.
  std::uint8_t strikeStateAt(std::uint32_t slot) const { return strikes_[slot]; }
  static constexpr std::uint8_t kCountBits = 3;
  static constexpr int kDeepBit = 2;
  /// The id (strikeOut's) of the first seed that struck out the candidate in this slot, if it
  /// was struck.
  std::uint32_t strikerAt(std::uint32_t slot) const { return striker_[slot]; }
  /// The id of the second seed that struck out the candidate in this slot, if it was struck twice
  /// (and reset kept second strikers).
  std::uint32_t secondStrikerAt(std::uint32_t slot) const { return secondStriker_[slot]; }

  /// @brief Strike out the candidates p that conflict with the seed:
  /// conflictDistance2(seed.x, p) < conflictRadius2(seed.g, g), the seed grid's test.
  /// @param seed the seed (length units; anywhere, also outside the tile)
  /// @param id the seed's id, kept by the candidates it strikes first (striker())
  void strikeOut(const SpacedPoint<D>& seed, std::uint32_t id) {
    for (const int k : active_) {
      const Class& c = classes_[std::size_t(k)];
      // No candidate of the class farther than r is in conflict (a hair more for the rounding of
      // the buckets' coordinates; the exact test decides).
      const double r = std::min(seed.g, c.gMax) * (1 + 1e-12) + c.slack;
      std::array<std::uint32_t, D> lo, hi;
      bool far = false;
      for (int a = 0; a < D; ++a) {
        far = far || seed.x[a] + r < c.box.lo[a] || seed.x[a] - r > c.box.hi[a];
        lo[a] = cellOf(c, a, seed.x[a] - r);
        hi[a] = cellOf(c, a, seed.x[a] + r);
      }
      if (!far) strikeRows(c, lo, hi, seed, id);
    }
  }

 private:
  static constexpr int kClasses = 40;
  /// Buckets per largest g of a class along axis 0 (its rows) and along the others: a strike
  /// scans a few long rows, whose ends are cut fine. Rows are short (measured on bench/run's
  /// graded scene: 5.5 candidates per row with cubes of half g), so their set-up outweighed the
  /// candidates' tests; 5 interleaved runs, the selection's thread seconds from 2 / 2 (cubes of
  /// half g): 2 / 1 0.85x, 4 / 1 0.81x, 8 / 1 0.79x, 16 / 1 0.79x (but drawing 1.03x: more
  /// buckets to lay out), 1 / 1 0.96x, 4 / 0.75 0.86x, 4 / 1.5 0.85x; with 8 / 1 the halo's
  /// strikes 0.77x, the filter 0.93x (sizes halved: 0.91x). The same strikes, the same seeds.
  static constexpr double kRowBuckets = 8;
  static constexpr double kCrossBuckets = 1;
  static constexpr double kMaxBucketsPerAxis = double(std::uint32_t{1} << 20);

  struct Class {
    AABB<D> box;            ///< of its candidates
    double gMax = 0;        ///< their largest g
    std::array<double, D> inverseSide{};  ///< 1 / a bucket's side along each axis
    double slack = 0;       ///< absolute widening for the rounding of coordinates this large
    std::array<std::uint32_t, D> size{};
    std::array<std::size_t, D> stride{};
    std::size_t firstBucket = 0;
  };

  /// The bucket coordinate along axis a of coordinate v, clamped to the class's grid.
  static std::uint32_t cellOf(const Class& c, int a, double v) {
    const double t = (v - c.box.lo[a]) * c.inverseSide[a];
    return std::uint32_t(std::clamp(t, 0.0, double(c.size[a] - 1)));
  }

  /// @brief The buckets [lo, hi] of the class, a row along axis 0 (contiguous slots) at a time,
  /// rows that follow each other in the slots as one range (a class a few buckets wide is one
  /// range per plane, or in all). One AVX2 function for all the rows: a call per row, with its
  /// set-up, cost more than the rows' lanes (measured, 7 interleaved runs: the selection's
  /// thread seconds 0.107 -> 0.101 on bench/run's graded scene, 0.403 -> 0.374 with sizes halved;
  /// the same seeds).
  void strikeRows(const Class& c, const std::array<std::uint32_t, D>& lo, const std::array<std::uint32_t, D>& hi,
                  const SpacedPoint<D>& seed, std::uint32_t id) {
    if (lanes_ == Lanes::Avx512) {
      strikeRowsAvx512(c, lo, hi, seed, id);
      return;
    }
    if (lanes_ == Lanes::Avx2) {
      strikeRowsAvx2(c, lo, hi, seed, id);
      return;
    }
    Rows rows{c, lo, hi};
    std::uint32_t first = 0, last = 0;
    while (nextRange(rows, first, last)) strikeScalar(seed, id, first, last);
  }

  /// strikeRows' rows of buckets: lo and hi's coordinates but axis 0's span them, `at` is the
  /// next one.
  struct Rows {
    const Class& c;
    const std::array<std::uint32_t, D>& lo;
    const std::array<std::uint32_t, D>& hi;
    std::array<std::uint32_t, D> at = lo;
    bool done = false;
  };

  /// @brief The next range of slots of the rows: the next row's and those of the rows after it
  /// that follow in the slots. False when no row is left.
  [[gnu::always_inline]] bool nextRange(Rows& rows, std::uint32_t& first, std::uint32_t& last) const {
    if (rows.done) return false;
    const auto slotsOfRow = [&](std::uint32_t& rowFirst, std::uint32_t& rowLast) {
      std::size_t row = rows.c.firstBucket;
      for (int a = 1; a < D; ++a) row += std::size_t(rows.at[a]) * rows.c.stride[a];
      rowFirst = start_[row + rows.lo[0]];
      rowLast = start_[row + rows.hi[0] + 1];
    };
    // Moves `at` to the next row; false past the last.
    const auto advance = [&] {
      int a = 1;
      for (; a < D && rows.at[a] == rows.hi[a]; ++a) rows.at[a] = rows.lo[a];
      if (a < D) ++rows.at[a];
      return a < D;
    };
    slotsOfRow(first, last);
    while (true) {
      if (!advance()) {
        rows.done = true;
        return true;
      }
      std::uint32_t rowFirst, rowLast;
      slotsOfRow(rowFirst, rowLast);
      if (rowFirst != last) return true;  // at: the row that starts the next range
      last = rowLast;
    }
  }

  /// strikeRows' rows, each range through strikeAvx2 (inlined: its set-up is made once).
  [[gnu::target("avx2")]] void strikeRowsAvx2(const Class& c, const std::array<std::uint32_t, D>& lo,
                                              const std::array<std::uint32_t, D>& hi, const SpacedPoint<D>& seed,
                                              std::uint32_t id) {
    Rows rows{c, lo, hi};
    std::uint32_t first = 0, last = 0;
    while (nextRange(rows, first, last)) strikeAvx2(seed, id, first, last);
  }

  /// The kernels' arrays, read through locals: stores through a byte pointer could alias the
  /// members, which every iteration would then reload.
  struct Arrays {
    std::array<const double*, D> coordinates;
    const double* spacing;
    std::uint8_t* strikes;
    std::uint32_t* striker;
    std::uint32_t* secondStriker;
    bool keepSecond;  ///< secondStrikers_
  };
  Arrays arrays() {
    Arrays a{{}, spacing_.data(), strikes_.data(), striker_.data(), secondStriker_.data(), secondStrikers_};
    for (int k = 0; k < D; ++k) a.coordinates[std::size_t(k)] = coordinates_[std::size_t(k)].data();
    return a;
  }

  /// strikeRows' rows, each range through strikeAvx512.
  [[gnu::target("avx512f,avx512vl,bmi2")]] void strikeRowsAvx512(const Class& c, const std::array<std::uint32_t, D>& lo,
                                                                 const std::array<std::uint32_t, D>& hi,
                                                                 const SpacedPoint<D>& seed, std::uint32_t id) {
    Rows rows{c, lo, hi};
    std::uint32_t first = 0, last = 0;
    while (nextRange(rows, first, last)) strikeAvx512(seed, id, first, last);
  }

  /// @brief strikeAvx2's test, 8 slots at a time in AVX-512 doubles, the lanes past last masked
  /// (no load, the strikes written back unchanged). The arithmetic is by the _round_ forms with
  /// the current rounding, which the compiler does not fuse into multiply-adds (AVX-512 has
  /// them): the same operations as conflictDistance2 and conflictRadius2, the same answers.
  /// Measured on bench/run's graded scene, 7 interleaved runs against strikeAvx2: the
  /// selection's thread seconds 0.065 -> 0.056, the halo's 0.023 -> 0.021; the same seeds.
  [[gnu::target("avx512f,avx512vl,bmi2"), gnu::always_inline]] void strikeAvx512(const SpacedPoint<D>& seed,
                                                                                 std::uint32_t id, std::uint32_t first,
                                                                                 std::uint32_t last) {
    constexpr int kRound = _MM_FROUND_CUR_DIRECTION;
    constexpr __mmask8 kAll = 0xff;  // the maskz forms with every lane: GCC 12's plain forms warn of an undefined operand
    constexpr std::uint64_t kLowBits = 0x0101010101010101u;
    const Arrays arrays = this->arrays();
    const auto& [coordinates, spacing, strikes, striker, secondStriker, keepSecond] = arrays;
    __m512d x[D];
    for (int a = 0; a < D; ++a) x[a] = _mm512_set1_pd(seed.x[a]);
    const __m256i ids = _mm256_set1_epi32(int(id));
    const __m512d g = _mm512_set1_pd(seed.g);
    const __m512d deepShare2 = _mm512_set1_pd(deepShare2_);
    for (std::uint32_t s = first; s < last; s += 8) {
      const __mmask8 valid = __mmask8((1u << std::min(last - s, 8u)) - 1);
      __m512d d2 = _mm512_setzero_pd();
      for (int a = 0; a < D; ++a) {
        const __m512d d = _mm512_maskz_sub_round_pd(kAll, x[a], _mm512_maskz_loadu_pd(valid, coordinates[a] + s), kRound);
        d2 = _mm512_maskz_add_round_pd(kAll, d2, _mm512_maskz_mul_round_pd(kAll, d, d, kRound), kRound);
      }
      const __m512d other = _mm512_maskz_loadu_pd(valid, spacing + s);  // seed.g < g ? seed.g : g, squared
      const __m512d m = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(g, other, _CMP_LT_OQ), other, g);
      const __m512d m2 = _mm512_maskz_mul_round_pd(kAll, m, m, kRound);
      const unsigned conflict = _mm512_mask_cmp_pd_mask(valid, d2, m2, _CMP_LT_OQ);
      const unsigned deep =
          _mm512_mask_cmp_pd_mask(valid, d2, _mm512_maskz_mul_round_pd(kAll, m2, deepShare2, kRound), _CMP_LT_OQ);
      // The 8 lanes' states as the bytes of a word, as strikeAvx2's 4.
      std::uint64_t n;
      std::memcpy(&n, strikes + s, sizeof n);
      const std::uint64_t hit = _pdep_u64(conflict, kLowBits);
      const std::uint64_t firstHit = hit & ~(n | (n >> 1)) & kLowBits;
      const std::uint64_t secondHit = hit & n & ~(n >> 1) & kLowBits;
      n += hit & ~(n & (n >> 1)) & kLowBits;
      n |= _pdep_u64(deep, kLowBits) << kDeepBit;
      std::memcpy(strikes + s, &n, sizeof n);
      _mm256_mask_storeu_epi32(striker + s, __mmask8(_pext_u64(firstHit, kLowBits)), ids);
      if (keepSecond) _mm256_mask_storeu_epi32(secondStriker + s, __mmask8(_pext_u64(secondHit, kLowBits)), ids);
    }
  }

  /// The exact test on the slots [first, last), one at a time.
  /// A strike is counted without branches (they would be unpredictable).
  void strikeScalar(const SpacedPoint<D>& seed, std::uint32_t id, std::uint32_t first, std::uint32_t last) {
    for (std::uint32_t s = first; s < last; ++s) {
      Vec<D> p;
      for (int a = 0; a < D; ++a) p[a] = coordinates_[a][s];
      const double d2 = conflictDistance2(seed.x, p), m2 = conflictRadius2(seed.g, spacing_[s]);
      const bool conflict = d2 < m2;
      const std::uint8_t n = strikes_[s], count = n & kCountBits;
      striker_[s] = conflict && count == 0 ? id : striker_[s];
      if (secondStrikers_) secondStriker_[s] = conflict && count == 1 ? id : secondStriker_[s];
      strikes_[s] = std::uint8_t((n + (conflict && count < 3)) | (d2 < m2 * deepShare2_ ? 1 << kDeepBit : 0));
    }
  }

  /// @brief The same test, 4 slots at a time in AVX2 doubles: the same operations in the same
  /// order as conflictDistance2 and conflictRadius2 (and no fused multiply-add), hence the same
  /// answers to the bit. The last group of the row masks its lanes from last on (rows are
  /// short: the scalar loop for them took a quarter of the strikes' time): their coordinates are
  /// not loaded, their strikes are written back unchanged. A striker is stored only in the lanes
  /// struck for the first time (a masked store: the selection's thread seconds 0.497 -> 0.486
  /// on the halved graded scene against a load, a blend and a store). The arrays through
  /// arrays().
  [[gnu::target("avx2"), gnu::always_inline]] void strikeAvx2(const SpacedPoint<D>& seed, std::uint32_t id, std::uint32_t first,
                                          std::uint32_t last) {
    const Arrays arrays = this->arrays();
    const auto& [coordinates, spacing, strikes, striker, secondStriker, keepSecond] = arrays;
    __m256d x[D];
    for (int a = 0; a < D; ++a) x[a] = _mm256_set1_pd(seed.x[a]);
    const __m128i ids = _mm_set1_epi32(int(id));
    const __m256d g = _mm256_set1_pd(seed.g);
    const __m256d deepShare2 = _mm256_set1_pd(deepShare2_);
    for (std::uint32_t s = first; s < last; s += 4) {
      const std::uint32_t lanes = std::min(last - s, 4u);
      const __m256i valid = _mm256_cmpgt_epi64(_mm256_set1_epi64x(lanes), _mm256_setr_epi64x(0, 1, 2, 3));
      __m256d d2 = _mm256_setzero_pd();
      for (int a = 0; a < D; ++a) {
        const __m256d d = _mm256_sub_pd(x[a], _mm256_maskload_pd(coordinates[a] + s, valid));
        d2 = _mm256_add_pd(d2, _mm256_mul_pd(d, d));
      }
      const __m256d other = _mm256_maskload_pd(spacing + s, valid);  // seed.g < g ? seed.g : g, squared
      const __m256d m = _mm256_blendv_pd(other, g, _mm256_cmp_pd(g, other, _CMP_LT_OQ));
      // A masked lane loads g = 0: m = 0, and d2 < 0 never holds.
      const __m256d m2 = _mm256_mul_pd(m, m);
      const int conflict = _mm256_movemask_pd(_mm256_cmp_pd(d2, m2, _CMP_LT_OQ));
      const int deep = _mm256_movemask_pd(_mm256_cmp_pd(d2, _mm256_mul_pd(m2, deepShare2), _CMP_LT_OQ));
      // The 4 lanes' states as the bytes of a word: counts 0 to 3 in the low two bits (both set
      // means 3), and the deep bit.
      std::uint32_t n;
      std::memcpy(&n, strikes + s, sizeof n);
      const std::uint32_t hit = kLaneBytes[conflict];
      const std::uint32_t firstHit = hit & ~(n | (n >> 1)) & 0x01010101u;  // struck now for the first time
      const std::uint32_t secondHit = hit & n & ~(n >> 1) & 0x01010101u;  // for the second time
      n += hit & ~(n & (n >> 1)) & 0x01010101u;
      n |= kLaneBytes[deep] << kDeepBit;
      std::memcpy(strikes + s, &n, sizeof n);
      const __m128i firstLanes = _mm_cmpgt_epi32(_mm_cvtepu8_epi32(_mm_cvtsi32_si128(int(firstHit))), _mm_setzero_si128());
      _mm_maskstore_epi32(reinterpret_cast<int*>(striker + s), firstLanes, ids);
      if (keepSecond) {
        const __m128i secondLanes =
            _mm_cmpgt_epi32(_mm_cvtepu8_epi32(_mm_cvtsi32_si128(int(secondHit))), _mm_setzero_si128());
        _mm_maskstore_epi32(reinterpret_cast<int*>(secondStriker + s), secondLanes, ids);
      }
    }
  }

  /// Bit j of the index set: byte j is 1.
  static constexpr std::uint32_t kLaneBytes[16] = {
      0x00000000u, 0x00000001u, 0x00000100u, 0x00000101u, 0x00010000u, 0x00010001u, 0x00010100u, 0x00010101u,
      0x01000000u, 0x01000001u, 0x01000100u, 0x01000101u, 0x01010000u, 0x01010001u, 0x01010100u, 0x01010101u};

  std::array<Class, kClasses> classes_{};
  std::vector<int> active_;              ///< classes with candidates
  std::vector<std::uint8_t> classOf_;    ///< of candidate i
  std::vector<std::uint32_t> bucketOf_;  ///< of candidate i
  std::vector<std::uint32_t> start_;     ///< of bucket b's slots
  std::vector<std::uint32_t> next_;      ///< the next free slot of each bucket, during reset
  std::array<std::vector<double>, D> coordinates_;  ///< of the candidates by slot
  std::vector<double> spacing_;                     ///< their g
  std::vector<std::uint32_t> slotOf_;    ///< of candidate i
  std::vector<std::uint8_t> strikes_;    ///< of slot s: the count (0 to 3, 3 or more) and the deep bit
  std::vector<std::uint32_t> striker_;   ///< of slot s: the id of its first striker
  std::vector<std::uint32_t> secondStriker_;  ///< of slot s: the id of its second striker (if kept)
  bool secondStrikers_ = false;              ///< whether reset asked for second strikers
  Lanes lanes_ = Lanes::Scalar;              ///< reset's strike kernel
  double deepShare2_ = 0;                    ///< reset's deepFraction, squared
};

}  // namespace wellspaced
