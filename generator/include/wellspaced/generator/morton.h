/// @file morton.h
/// @brief Morton (Z-order) codes of D-dimensional integer coordinates, and node keys of a linear
///        hierarchical tree (quadtree in 2D, octree in 3D).
#pragma once

#include <array>
#include <cstdint>

namespace wellspaced {

/// Deepest tree level; each coordinate has kMaxTreeLevel bits, so a 3D code takes 57 bits and
/// an octree leaf (code, level, inside) packs into 64.
constexpr int kMaxTreeLevel = 19;

namespace detail {
inline std::uint64_t spreadBits3(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
inline std::uint64_t compactBits3(std::uint64_t v) {
  v &= 0x1249249249249249ULL;
  v = (v ^ (v >> 2)) & 0x10c30c30c30c30c3ULL;
  v = (v ^ (v >> 4)) & 0x100f00f00f00f00fULL;
  v = (v ^ (v >> 8)) & 0x1f0000ff0000ffULL;
  v = (v ^ (v >> 16)) & 0x1f00000000ffffULL;
  v = (v ^ (v >> 32)) & 0x1fffff;
  return v;
}
inline std::uint64_t spreadBits2(std::uint64_t v) {
  v &= 0xffffffff;
  v = (v | v << 16) & 0x0000ffff0000ffffULL;
  v = (v | v << 8) & 0x00ff00ff00ff00ffULL;
  v = (v | v << 4) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v | v << 2) & 0x3333333333333333ULL;
  v = (v | v << 1) & 0x5555555555555555ULL;
  return v;
}
inline std::uint64_t compactBits2(std::uint64_t v) {
  v &= 0x5555555555555555ULL;
  v = (v ^ (v >> 1)) & 0x3333333333333333ULL;
  v = (v ^ (v >> 2)) & 0x0f0f0f0f0f0f0f0fULL;
  v = (v ^ (v >> 4)) & 0x00ff00ff00ff00ffULL;
  v = (v ^ (v >> 8)) & 0x0000ffff0000ffffULL;
  v = (v ^ (v >> 16)) & 0xffffffffULL;
  return v;
}
}  // namespace detail

template <int D>
using ICoord = std::array<std::uint32_t, D>;

/// Interleave the coordinates' bits (x in the lowest bit).
template <int D>
std::uint64_t mortonEncode(const ICoord<D>& c) {
  if constexpr (D == 3)
    return detail::spreadBits3(c[0]) | detail::spreadBits3(c[1]) << 1 | detail::spreadBits3(c[2]) << 2;
  else
    return detail::spreadBits2(c[0]) | detail::spreadBits2(c[1]) << 1;
}

template <int D>
ICoord<D> mortonDecode(std::uint64_t m) {
  ICoord<D> c;
  for (int i = 0; i < D; ++i)
    c[i] = static_cast<std::uint32_t>(D == 3 ? detail::compactBits3(m >> i) : detail::compactBits2(m >> i));
  return c;
}

/// The parity class of the cell with this code (bit k: the parity of coordinate k), one of 2^D:
/// two cells of one class at one level share no face, edge or corner.
template <int D>
int parityClass(std::uint64_t code) {
  const ICoord<D> c = mortonDecode<D>(code);
  int cls = 0;
  for (int k = 0; k < D; ++k) cls |= int(c[k] & 1) << k;
  return cls;
}

/// Call f(step, neighbour) for the cell with this code at `level` and each cell of that level
/// sharing a face, edge or corner with it: step = sum_k (s_k + 1) 3^k for the offsets s_k in
/// {-1, 0, 1} (the cell itself: kSelfStep<D>), neighbour its code. Cells beyond the level's
/// range are skipped.
template <int D>
constexpr int kSelfStep = D == 3 ? 13 : 4;
template <int D, class F>
void forEachAdjacentCell(int level, std::uint64_t code, const F& f) {
  const ICoord<D> c = mortonDecode<D>(code);
  const long cells = long(1) << level;
  for (int step = 0; step < (D == 3 ? 27 : 9); ++step) {
    ICoord<D> n;
    bool valid = true;
    for (int k = 0, s = step; k < D; ++k, s /= 3) {
      const long v = long(c[k]) + s % 3 - 1;
      valid = valid && v >= 0 && v < cells;
      n[k] = std::uint32_t(v);
    }
    if (valid) f(step, mortonEncode<D>(n));
  }
}

/// Key of the tree node at `level` with Morton code `morton` (of its coordinates at that level):
/// a leading 1 bit above the code makes keys of different levels distinct.
template <int D>
std::uint64_t nodeKey(int level, std::uint64_t morton) {
  return (std::uint64_t{1} << (D * level)) | morton;
}

}  // namespace wellspaced
