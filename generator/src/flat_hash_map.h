/// @file flat_hash_map.h
/// @brief An open-addressing hash map from nonzero 64-bit keys (cell keys, which carry a level
///        above their coordinates) to 32-bit values: linear probing, no deletion; the filter's
///        seed index, and the octree balance's set of split nodes (values unused).
#pragma once

#include <cstdint>
#include <vector>

#include "wellspaced/generator/random.h"

namespace wellspaced {

class FlatHashMap {
 public:
  static constexpr std::uint32_t kAbsent = 0xffffffffu;

  explicit FlatHashMap(std::size_t expected = 16) { rehash(2 * expected); }

  /// The value of key, or kAbsent.
  std::uint32_t find(std::uint64_t key) const {
    const Slot& s = slot(key);
    return s.key == key ? s.value : kAbsent;
  }
  bool contains(std::uint64_t key) const { return slot(key).key == key; }
  /// Insert key with value, or overwrite its value; returns the previous value or kAbsent.
  std::uint32_t put(std::uint64_t key, std::uint32_t value) {
    if (2 * (size_ + 1) > slots_.size()) rehash(2 * slots_.size());
    Slot& s = slot(key);
    const std::uint32_t previous = s.key == key ? s.value : kAbsent;
    if (s.key != key) {
      s.key = key;
      ++size_;
    }
    s.value = value;
    return previous;
  }
  std::size_t size() const { return size_; }

 private:
  struct Slot {
    std::uint64_t key = 0;  // 0: empty
    std::uint32_t value = kAbsent;
  };
  Slot& slot(std::uint64_t key) const {
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = mix64(key) & mask;; i = (i + 1) & mask)
      if (slots_[i].key == key || slots_[i].key == 0) return slots_[i];
  }
  void rehash(std::size_t capacity) {
    std::size_t n = 16;
    while (n < capacity) n *= 2;
    std::vector<Slot> old(n);
    old.swap(slots_);
    for (const Slot& s : old)
      if (s.key != 0) slot(s.key) = s;
  }

  mutable std::vector<Slot> slots_;
  std::size_t size_ = 0;
};

}  // namespace wellspaced
