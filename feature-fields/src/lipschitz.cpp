/// @file lipschitz.cpp
/// @brief Branch and bound for a formula's Lipschitz constant over a box region.
///
/// Soundness: the boxes that are never refined ("leaves") always cover the region, and the
/// result is at least every leaf's local bound field.lipschitz(leaf). A function that is
/// L-Lipschitz on every box of a finite cover of a convex region by closed boxes is L-Lipschitz on
/// the region (split the segment [x, y] at the finitely many box crossings and add up).
/// A box whose bound is <= the best bound already proven by a leaf is kept as a leaf without
/// refinement: it cannot raise the result.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {

namespace {

/// Total boxes evaluated before refinement stops; the remaining boxes then count as leaves.
constexpr int kMaxBoxes = 200000;

template <int D>
struct Item {
  AABB<D> box;
  int depth;
  double bound;
};

}  // namespace

template <int D>
LipschitzBound boundLipschitz(const SpacingField<D>& field, const AABB<D>& region, int maxDepth) {
  if (region.empty()) throw std::invalid_argument("boundLipschitz: the region is empty");
  maxDepth = std::max(maxDepth, 0);
  constexpr int kChildren = 1 << D;

  LipschitzBound out;
  std::vector<Item<D>> stack;
  stack.push_back({region, 0, field.lipschitz(region)});
  out.boxesExamined = 1;
  double best = 0;  // max of the local bounds of the leaves so far
  int leaves = 0;
  bool budgetHit = false;

  std::array<Item<D>, kChildren> children;
  while (!stack.empty()) {
    const Item<D> it = stack.back();
    stack.pop_back();
    if (it.bound <= best) {  // a leaf that cannot raise the result
      ++leaves;
      continue;
    }
    if (it.depth >= maxDepth) {
      best = it.bound;
      ++leaves;
      continue;
    }
    if (out.boxesExamined + kChildren > kMaxBoxes) {
      // Out of budget: this box and all pending ones become leaves.
      budgetHit = true;
      best = std::max(best, it.bound);
      ++leaves;
      for (const auto& p : stack) best = std::max(best, p.bound);
      leaves += static_cast<int>(stack.size());
      stack.clear();
      break;
    }
    const Vec<D> mid = it.box.center();
    for (int m = 0; m < kChildren; ++m) {
      AABB<D> b;
      for (int i = 0; i < D; ++i) {
        const bool upper = (m >> i) & 1;
        b.lo[i] = upper ? mid[i] : it.box.lo[i];
        b.hi[i] = upper ? it.box.hi[i] : mid[i];
      }
      children[m] = {b, it.depth + 1, field.lipschitz(b)};
    }
    out.boxesExamined += kChildren;
    // Pop the largest bound first: the best leaf bound rises early, so more boxes are pruned.
    std::sort(children.begin(), children.end(),
              [](const Item<D>& a, const Item<D>& b) { return a.bound < b.bound; });
    for (const auto& c : children) stack.push_back(c);
  }

  out.alpha = best;
  out.method = "max of local bounds over an adaptive cover of the region (" +
               std::to_string(out.boxesExamined) + " boxes, " + std::to_string(leaves) +
               " leaves, depth \u2264 " + std::to_string(maxDepth) +
               (budgetHit ? ", box budget reached" : "") +
               "); min terms that never attain the minimum in a box do not count";
  return out;
}

template LipschitzBound boundLipschitz<2>(const SpacingField<2>&, const AABB<2>&, int);
template LipschitzBound boundLipschitz<3>(const SpacingField<3>&, const AABB<3>&, int);

}  // namespace wellspaced
