/// @file random.h
/// @brief Counter-based randomness: every random number is a hash of (seed, what it is for), so
///        results never depend on the order or the thread in which they are drawn.
#pragma once

#include <cstdint>

namespace wellspaced {

/// SplitMix64's finalizer: a bijective 64-bit mixer with good avalanche.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// A uniform double in [0, 1) from the top 53 bits of a 64-bit value.
inline double unitInterval(std::uint64_t bits) {
  return double(bits >> 11) * 0x1.0p-53;
}

}  // namespace wellspaced
