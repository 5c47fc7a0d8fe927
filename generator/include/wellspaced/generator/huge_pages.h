/// @file huge_pages.h
/// @brief Large buffers on 2 MiB pages. The first touch of fresh memory costs a page fault per
///        4 KiB page, which dominates filling a large array on the benchmark machine (a VM:
///        allocating and first touching 32 MiB takes 0.25 s on 4 KiB pages, 0.03 s on 2 MiB
///        pages); with transparent huge pages in "madvise" mode (Debian's default) only advised
///        regions get them.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace wellspaced {

/// Ask the kernel to back the whole 2 MiB pages of [data, data + bytes) with huge pages (a hint:
/// nothing happens where the system does not support it).
inline void adviseHugePages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// Room for n elements in v, advised onto huge pages when that is at least one huge page (2 MiB;
/// smaller buffers mostly come from memory the allocator has touched already). Measured on the
/// 10^5 cube with 2 threads, 12 interleaved runs: from 4 MiB to 2 MiB the octree's median went
/// 10.6 -> 5.3 ms (its levels of 2-4 MiB faulted 4 KiB pages from both threads at once; with 1
/// thread it takes 5.0 ms either way), the 10^6 cube and the graded scene did not change.
template <class T>
void reserveLarge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  if (n * sizeof(T) >= (std::size_t{1} << 21)) adviseHugePages(v.data(), n * sizeof(T));
}

}  // namespace wellspaced
