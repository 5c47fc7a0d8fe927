#include "wellspaced/generator/octree.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>

#include "format_count.h"
#include "wellspaced/errors.h"

namespace wellspaced {

template <int D>
AABB<D> BalancedOctree<D>::nodeBox(int level, const ICoord<D>& c) const {
  const double s = side(level);
  AABB<D> b;
  for (int i = 0; i < D; ++i) {
    b.lo[i] = rootLo_[i] + s * c[i];
    b.hi[i] = b.lo[i] + s;
  }
  return b;
}

template <int D>
AABB<D> BalancedOctree<D>::leafBox(const OctreeLeaf& leaf) const {
  return nodeBox(leaf.level, mortonDecode<D>(leaf.code >> (D * (kMaxTreeLevel - leaf.level))));
}

template <int D>
long BalancedOctree<D>::findLeaf(const Vec<D>& x) const {
  const double cells = double(std::uint64_t{1} << kMaxTreeLevel);
  ICoord<D> c;
  for (int i = 0; i < D; ++i) {
    const double t = (x[i] - rootLo_[i]) / rootSide_;
    if (!(t >= 0 && t <= 1)) return -1;
    c[i] = static_cast<std::uint32_t>(std::min(cells - 1, std::floor(t * cells)));
  }
  const std::uint64_t code = mortonEncode<D>(c);
  auto it = std::upper_bound(leaves_.begin(), leaves_.end(), code,
                             [](std::uint64_t v, const OctreeLeaf& l) { return v < l.code; });
  if (it == leaves_.begin()) return -1;
  --it;
  const int shift = D * (kMaxTreeLevel - it->level);
  return (it->code >> shift) == (code >> shift) ? long(it - leaves_.begin()) : -1;
}

template <int D>
BalancedOctree<D>::BalancedOctree(const CsgDomain<D>& domain, const LowerBound& gLowerBound,
                                  const OctreeOptions& options) {
  const AABB<D> bounds = domain.bounds();
  rootLo_ = bounds.lo;
  rootSide_ = bounds.maxExtent();
  constexpr int kChildren = 1 << D;
  const double splitFactor = std::sqrt(double(D)) / options.oversampling;
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);

  // The tree is represented by its internal nodes; every child of an internal node that is not
  // internal itself is a leaf. Keys: nodeKey(level, morton at that level).
  std::unordered_set<std::uint64_t> internal;
  std::vector<std::vector<std::uint64_t>> internalByLevel(kMaxTreeLevel + 1);
  auto isInternal = [&](int level, std::uint64_t m) { return internal.count(nodeKey<D>(level, m)) != 0; };
  auto makeInternal = [&](int level, std::uint64_t m) {
    internal.insert(nodeKey<D>(level, m));
    internalByLevel[level].push_back(m);
  };
  auto classifyNode = [&](int level, std::uint64_t m) {
    return domain.classify(nodeBox(level, mortonDecode<D>(m)));
  };

  // Top-down, level by level: split while a leaf is too large for g over it.
  std::vector<std::uint64_t> frontier{0};
  std::uint64_t leafCount = 0;
  for (int level = 0; !frontier.empty(); ++level) {
    std::vector<std::uint8_t> decision(frontier.size());  // 0 leaf, 1 split, 2 too deep
    const double threshold = splitFactor * side(level);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, frontier.size(), [&](std::size_t i) {
        const AABB<D> box = nodeBox(level, mortonDecode<D>(frontier[i]));
        if (domain.classify(box) == BoxClass::Outside) return;
        if (gLowerBound(box) < threshold) decision[i] = level < kMaxTreeLevel ? 1 : 2;
      });
    });
    // Refuse before allocating the next level.
    const std::uint64_t splits = std::uint64_t(std::count(decision.begin(), decision.end(), std::uint8_t{1}));
    const std::uint64_t leavesSoFar = leafCount + frontier.size() - splits;
    if (leavesSoFar + splits * kChildren > options.maxLeaves)
      throw LimitError("the spacing needs more than " + formatCount(double(leavesSoFar + splits * kChildren)) +
                       " octree leaves, more than the limit " + formatCount(double(options.maxLeaves)) +
                       "; coarsen the spacing or raise the point limit");
    std::vector<std::uint64_t> next;
    next.reserve(splits * kChildren);
    for (std::size_t i = 0; i < frontier.size(); ++i) {
      if (decision[i] == 2) ++unresolved_;
      if (decision[i] != 1) {
        ++leafCount;
        continue;
      }
      makeInternal(level, frontier[i]);
      for (int c = 0; c < kChildren; ++c) next.push_back(frontier[i] << D | std::uint64_t(c));
    }
    depth_ = std::max(depth_, level);
    frontier.swap(next);
  }

  // 2:1 balance, from the deepest leaves up. A leaf at level l needs every same-size neighbour
  // cell to lie in a node of level >= l-1, i.e. the neighbour's grandparent (level l-2) to be
  // internal; otherwise the deepest existing ancestor's leaf is split down to level l-2.
  // Splits create leaves at levels < l only, so every leaf is examined at its own level.
  const std::uint64_t splitsBefore = internal.size();
  for (int level = depth_; level >= 2; --level) {
    const std::uint32_t cellsAtLevel = std::uint32_t{1} << level;
    const auto& parents = internalByLevel[level - 1];
    for (std::size_t pi = 0; pi < parents.size(); ++pi) {
      for (int child = 0; child < kChildren; ++child) {
        const std::uint64_t m = parents[pi] << D | std::uint64_t(child);
        if (isInternal(level, m) || classifyNode(level, m) == BoxClass::Outside) continue;
        const ICoord<D> c = mortonDecode<D>(m);
        const std::uint64_t ownGrandparent = m >> (2 * D);
        for (int offset = 0; offset < (D == 3 ? 27 : 9); ++offset) {
          ICoord<D> n = c;
          bool valid = true;
          for (int i = 0, o = offset; i < D; ++i, o /= 3) {
            const long v = long(c[i]) + (o % 3) - 1;
            valid = valid && v >= 0 && v < long(cellsAtLevel);
            n[i] = std::uint32_t(v);
          }
          if (!valid) continue;
          const std::uint64_t mn = mortonEncode<D>(n);
          if ((mn >> (2 * D)) == ownGrandparent || isInternal(level - 2, mn >> (2 * D))) continue;
          int a = level - 3;
          while (a > 0 && !isInternal(a, mn >> (D * (level - a)))) --a;
          for (int l = a + 1; l <= level - 2; ++l) {
            const std::uint64_t node = mn >> (D * (level - l));
            if (classifyNode(l, node) == BoxClass::Outside) break;
            makeInternal(l, node);
          }
        }
      }
    }
  }
  balanceSplits_ = (internal.size() - splitsBefore) * (kChildren - 1);

  // Collect the kept leaves in Morton order.
  if (internal.empty()) {
    const BoxClass cls = classifyNode(0, 0);
    if (cls != BoxClass::Outside) leaves_.push_back({0, 0, cls == BoxClass::Inside});
    return;
  }
  for (int level = 0; level < kMaxTreeLevel; ++level) {
    const auto& parents = internalByLevel[level];
    std::vector<OctreeLeaf> found(parents.size() * kChildren);
    std::vector<std::uint8_t> keep(found.size(), 0);
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, parents.size(), [&](std::size_t pi) {
        for (int child = 0; child < kChildren; ++child) {
          const std::uint64_t m = parents[pi] << D | std::uint64_t(child);
          if (isInternal(level + 1, m)) continue;
          const BoxClass cls = classifyNode(level + 1, m);
          if (cls == BoxClass::Outside) continue;
          const std::size_t k = pi * kChildren + child;
          found[k] = {m << (D * (kMaxTreeLevel - level - 1)), std::uint8_t(level + 1), cls == BoxClass::Inside};
          keep[k] = 1;
        }
      });
    });
    for (std::size_t k = 0; k < found.size(); ++k)
      if (keep[k]) leaves_.push_back(found[k]);
  }
  std::sort(leaves_.begin(), leaves_.end(),
            [](const OctreeLeaf& a, const OctreeLeaf& b) { return a.code < b.code; });
}

template class BalancedOctree<2>;
template class BalancedOctree<3>;

}  // namespace wellspaced
