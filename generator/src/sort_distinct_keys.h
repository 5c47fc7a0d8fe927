/// @file sort_distinct_keys.h
/// @brief Sorting the distinct 64-bit keys of a filter tile (priority, place) by their top bits.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace wellspaced {

/// @brief Sort distinct keys ascending, as std::sort would: a stable scatter into buckets of
/// their top bits (about one key per bucket for hashed keys), then insertion sort within each
/// (std::sort for a bucket that holds many). Measured on the 10^6-seed cube, 1 thread: the
/// surfaces' per-tile sorts of (priority, place), 15.3 -> 3.1 ms of thread time.
/// @param[in,out] keys the keys, sorted on return
/// @param scratch, counts reused memory
inline void sortDistinctKeys(std::vector<std::uint64_t>& keys, std::vector<std::uint64_t>& scratch,
                             std::vector<std::uint32_t>& counts) {
  const std::size_t n = keys.size();
  if (n < 64) {
    std::sort(keys.begin(), keys.end());
    return;
  }
  int bits = 1;
  while (bits < 16 && (std::size_t{1} << bits) < n) ++bits;
  const int shift = 64 - bits;
  counts.assign((std::size_t{1} << bits) + 1, 0);
  for (const std::uint64_t k : keys) ++counts[(k >> shift) + 1];
  for (std::size_t b = 1; b < counts.size(); ++b) counts[b] += counts[b - 1];
  scratch.resize(n);
  {
    std::vector<std::uint32_t>::iterator next = counts.begin();  // bucket b's next place: counts[b]
    for (const std::uint64_t k : keys) scratch[next[std::ptrdiff_t(k >> shift)]++] = k;
  }
  // counts[b] is now bucket b's end, and bucket b begins at bucket b - 1's end.
  constexpr std::uint32_t kInsertionMost = 32;
  for (std::size_t b = 0, begin = 0; b + 1 < counts.size(); begin = counts[b++]) {
    const std::size_t end = counts[b];
    if (end - begin > kInsertionMost) {
      std::sort(scratch.begin() + std::ptrdiff_t(begin), scratch.begin() + std::ptrdiff_t(end));
      continue;
    }
    for (std::size_t i = begin + 1; i < end; ++i) {
      const std::uint64_t k = scratch[i];
      std::size_t j = i;
      for (; j > begin && scratch[j - 1] > k; --j) scratch[j] = scratch[j - 1];
      scratch[j] = k;
    }
  }
  keys.swap(scratch);
}

}  // namespace wellspaced
