/// @file huge_pages.h
/// @brief Large buffers on 2 MiB pages. The first touch of fresh memory costs a page fault per
///        4 KiB page, which dominates filling a large array on the benchmark machine (a VM:
///        allocating and first touching 32 MiB takes 0.25 s on 4 KiB pages, 0.03 s on 2 MiB
///        pages); with transparent huge pages in "madvise" mode (Debian's default) only advised
///        regions get them.
#pragma once

#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

namespace wellspaced {

constexpr std::size_t kHugePageBytes = std::size_t{1} << 21;

/// bytes rounded up to whole huge pages.
inline std::size_t wholeHugePages(std::size_t bytes) {
  return (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
}

/// Ask the kernel to back the whole 2 MiB pages of [data, data + bytes) with huge pages (a hint:
/// nothing happens where the system does not support it).
inline void adviseHugePages(const void* data, std::size_t bytes) {
#ifdef MADV_HUGEPAGE
  constexpr std::uintptr_t kMask = kHugePageBytes - 1;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kMask) & ~kMask;
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~kMask;
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// @brief bytes of fresh memory (rounded up to whole 2 MiB pages) at a 2 MiB boundary, advised
/// onto huge pages; release with unmapHugePages(p, bytes) and the same bytes.
/// @throw std::bad_alloc if the system refuses the memory
inline void* mapHugePages(std::size_t bytes) {
  bytes = wholeHugePages(bytes);
  void* raw = mmap(nullptr, bytes + kHugePageBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const std::uintptr_t start = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = wholeHugePages(start);
  const std::size_t head = aligned - start;  // unmap what sticks out on either side
  if (head > 0) munmap(raw, head);
  munmap(reinterpret_cast<void*>(aligned + bytes), kHugePageBytes - head);
  adviseHugePages(reinterpret_cast<void*>(aligned), bytes);
  return reinterpret_cast<void*>(aligned);
}

/// Release memory of mapHugePages(bytes).
inline void unmapHugePages(void* p, std::size_t bytes) {
  if (p) munmap(p, wholeHugePages(bytes));
}

/// @brief Advise a large buffer of the allocator's onto huge pages: at least one huge page
/// (smaller buffers mostly come from memory the allocator has touched already). Measured on the
/// 10^5 cube with 2 threads, 12 interleaved runs: from 4 MiB to 2 MiB the octree's median went
/// 10.6 -> 5.3 ms (its levels of 2-4 MiB faulted 4 KiB pages from both threads at once; with 1
/// thread it takes 5.0 ms either way), the 10^6 cube and the graded scene did not change.
inline void adviseLargeBuffer(const void* data, std::size_t bytes) {
  if (bytes >= kHugePageBytes) adviseHugePages(data, bytes);
}

/// @brief n elements of a trivially copyable T on huge pages (mapHugePages), left uninitialized:
/// the threads that first write them fault their pages in (a vector's resize zeroes them all
/// first, on one thread: measured on the 10^6 cube's surface candidates, 7.5-30 ms of the
/// boundary pass). Mapped, not from the allocator: an array of less than two huge pages from the
/// allocator rarely holds a whole aligned one to advise, so it faulted 4 KiB pages (the 10^5
/// cube's 2 MB of surface candidates: 5 ms of moving them in). Measured, the boundary pass, 8 /
/// 5 / 2 interleaved runs, min and median, before -> after: 10^5 cube 19.9 / 28.2 -> 15.7 / 19.7
/// ms, 10^6 58 / 74 -> 58 / 73 ms, 10^7 307 / 356 -> 267 / 289 ms.
template <class T>
class LargeArray {
  static_assert(std::is_trivially_copyable_v<T>, "LargeArray leaves its elements uninitialized");

 public:
  /// @throw std::bad_alloc if the system refuses the memory
  explicit LargeArray(std::size_t n) : data_(static_cast<T*>(mapHugePages(bytesFor(n)))), size_(n) {}
  LargeArray(const LargeArray&) = delete;
  LargeArray& operator=(const LargeArray&) = delete;
  ~LargeArray() { unmapHugePages(data_, bytesFor(size_)); }

  T* data() { return data_; }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }

 private:
  static std::size_t bytesFor(std::size_t n) { return std::max<std::size_t>(n * sizeof(T), 1); }  // a page even for none

  T* data_;
  std::size_t size_;
};

/// @brief Fault in the pages of [data, data + bytes) for writing, in one system call
/// (MADV_POPULATE_WRITE, Linux 5.14; a no-op where it is missing): on the benchmark machine a
/// page fault per 4 KiB page costs about 8 us (2.1 ms per MiB), this 0.11-0.15 ms per MiB.
/// The contents do not change. For memory the caller is about to write all of.
inline void populatePages(const void* data, std::size_t bytes) {
#ifdef MADV_POPULATE_WRITE
  constexpr std::uintptr_t kPage = 4096;
  const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(data) & ~(kPage - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes + kPage - 1) & ~(kPage - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
#else
  (void)data;
  (void)bytes;
#endif
}

/// @brief An allocator whose resize() leaves new elements default-initialized (for a trivial T:
/// untouched) instead of zeroing them, so that the threads that write them in parallel are the
/// ones that fault their pages in: a zeroing resize does it on one thread first.
template <class T>
class DefaultInitAllocator : public std::allocator<T> {
 public:
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  template <class U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

/// Room for n elements in v, advised onto huge pages when large (adviseLargeBuffer).
template <class T, class Allocator>
void reserveLarge(std::vector<T, Allocator>& v, std::size_t n) {
  v.reserve(n);
  adviseLargeBuffer(v.data(), n * sizeof(T));
}

/// reserveLarge(v, n) with the n elements' pages faulted in (populatePages): for a vector about
/// to be filled.
template <class T, class Allocator>
void reservePopulated(std::vector<T, Allocator>& v, std::size_t n) {
  reserveLarge(v, n);
  populatePages(v.data(), n * sizeof(T));
}

}  // namespace wellspaced
