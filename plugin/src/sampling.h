/// @file sampling.h
/// @brief Internal: the first points of a counter-based candidate sequence that pass a test,
///        evaluated in parallel batches yet independent of the thread count.
#pragma once

#include <tbb/parallel_for.h>

#include <cstdint>
#include <vector>

#include "wellspaced/mesh.h"

namespace wellspaced {

/// @brief The first `count` points of candidate(0), candidate(1), ... that accept() keeps, in index
/// order; fewer if maxCandidates are exhausted first.
/// @param candidate i -> Point3, a pure function of i
/// @param accept Point3 -> bool, thread-safe
template <class Candidate, class Accept>
std::vector<Point3> firstAccepted(std::uint64_t count, std::uint64_t maxCandidates, const Candidate& candidate,
                                  const Accept& accept) {
  constexpr std::uint64_t kBatch = 1 << 16;
  std::vector<Point3> kept;
  kept.reserve(count);
  std::vector<Point3> batch(kBatch);
  std::vector<char> ok(kBatch);
  for (std::uint64_t start = 0; kept.size() < count && start < maxCandidates; start += kBatch) {
    const std::uint64_t n = std::min(kBatch, maxCandidates - start);
    tbb::parallel_for(std::uint64_t{0}, n, [&](std::uint64_t i) {
      batch[i] = candidate(start + i);
      ok[i] = accept(batch[i]);
    });
    for (std::uint64_t i = 0; i < n && kept.size() < count; ++i)
      if (ok[i]) kept.push_back(batch[i]);
  }
  return kept;
}

}  // namespace wellspaced
