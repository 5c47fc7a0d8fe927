/// @file code_index.h
/// @brief CodeIndex: items grouped by a code of a bounded range (the tiles and the fixed seeds of
///        the filter by the Morton code of their tile), found by code in constant time where
///        the range is small beside the items.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace wellspaced {

/// @brief Items 0..n-1 grouped by their codes in [0, codes): itemsOf(code) gives the items of a
/// code in ascending order. Where the range is small beside the items (codes <= kDensePerItem n
/// + kDenseSlack) the groups' starts are a dense table filled by a counting sort, and a lookup is
/// two reads; otherwise the items are sorted by (code, item) and a lookup is a binary search.
/// Both give the same items in the same order. Measured on the 10^7-seed cube (32,768 tile
/// codes, 29,791 tiles, 230,000 fixed seeds), against binary searches of sorted pairs: the
/// filter's serial planning (the tiles' dependencies, the fixed seeds by tile, with the
/// shallowest leaf level from the tree) 75 -> 23 ms, the halos' thread seconds 0.564 -> 0.522
/// and the filter phase 1.594 -> 1.507 s (3 interleaved runs, medians; the 10^6 cube, 7 runs:
/// 0.161 -> 0.155 s).
class CodeIndex {
 public:
  CodeIndex() = default;

  /// @param n the items
  /// @param codes the codes' range: every codeOf(i) < codes
  /// @param codeOf codeOf(i) -> std::uint64_t, the code of item i
  /// @throw std::invalid_argument if a code is out of range or n does not fit 32 bits
  template <class CodeOf>
  CodeIndex(std::size_t n, std::uint64_t codes, const CodeOf& codeOf) {
    if (n > std::numeric_limits<std::uint32_t>::max())
      throw std::invalid_argument("CodeIndex: expected fewer than 2^32 items, got " + std::to_string(n));
    std::vector<std::uint64_t> code(n);
    for (std::size_t i = 0; i < n; ++i) {
      code[i] = codeOf(i);
      if (code[i] >= codes)
        throw std::invalid_argument("CodeIndex: code " + std::to_string(code[i]) + " of item " + std::to_string(i) +
                                    " is not below the range " + std::to_string(codes));
    }
    items_.resize(n);
    if (double(codes) <= kDensePerItem * double(n) + kDenseSlack) {
      start_.assign(std::size_t(codes) + 1, 0);
      for (std::size_t i = 0; i < n; ++i) ++start_[std::size_t(code[i]) + 1];
      for (std::size_t c = 0; c < std::size_t(codes); ++c) start_[c + 1] += start_[c];
      std::vector<std::uint32_t> next(start_.begin(), start_.end() - 1);
      for (std::size_t i = 0; i < n; ++i) items_[next[std::size_t(code[i])]++] = std::uint32_t(i);
      return;
    }
    std::vector<std::pair<std::uint64_t, std::uint32_t>> sorted(n);
    for (std::size_t i = 0; i < n; ++i) sorted[i] = {code[i], std::uint32_t(i)};
    std::sort(sorted.begin(), sorted.end());
    codes_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      codes_[i] = sorted[i].first;
      items_[i] = sorted[i].second;
    }
  }

  /// The items of this code (any code; none beyond the range), ascending: [first, second).
  std::pair<const std::uint32_t*, const std::uint32_t*> itemsOf(std::uint64_t code) const {
    const std::uint32_t* items = items_.data();
    if (!start_.empty()) {
      if (code >= start_.size() - 1) return {items, items};
      return {items + start_[std::size_t(code)], items + start_[std::size_t(code) + 1]};
    }
    const auto first = std::lower_bound(codes_.begin(), codes_.end(), code);
    const auto last = std::upper_bound(first, codes_.end(), code);
    return {items + (first - codes_.begin()), items + (last - codes_.begin())};
  }

  /// Whether lookups go through the dense table.
  bool dense() const { return !start_.empty(); }

 private:
  /// The dense table's entries allowed per item, beyond kDenseSlack: it is filled and read once
  /// per code, the sort touches each item log2(n) times.
  static constexpr double kDensePerItem = 16;
  static constexpr double kDenseSlack = 65536;
  std::vector<std::uint32_t> items_;   ///< by (code, item)
  std::vector<std::uint32_t> start_;   ///< dense: the first item of each code, and n
  std::vector<std::uint64_t> codes_;   ///< sparse: items_'s codes
};

}  // namespace wellspaced
