/// @file octree.h
/// @brief A 2:1-balanced hierarchical tree (quadtree in 2D, octree in 3D) whose leaf sizes track
///        a spacing function g, with the leaves fully outside the domain dropped.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/csg/vec.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/morton.h"

namespace wellspaced {

struct OctreeOptions {
  int oversampling = 2;            ///< L: a leaf of side s is split while min g over it < sqrt(D) s / L
  std::uint64_t maxLeaves = 1'000'000'000;  ///< refuse (LimitError) before exceeding this
  int threads = 0;                 ///< 0: all cores (the tree never depends on it)
};

/// A leaf, identified by its level and the Morton code of its lower corner at kMaxTreeLevel.
struct OctreeLeaf {
  std::uint64_t code = 0;
  std::uint8_t level = 0;
  bool inside = false;  ///< provably inside the domain (no membership test needed for its points)
};

template <int D>
class BalancedOctree {
 public:
  /// Sound lower bound of g over a closed box.
  using LowerBound = std::function<double(const AABB<D>&)>;

  /// @brief Build the tree over the cube of side domain.bounds().maxExtent() at bounds().lo.
  /// Split rule (the 1-sample guarantee): a leaf of side s is split while lowerBound(leaf) <
  /// sqrt(D) * s / L, so each of its L^D cells has a diameter <= g anywhere in it. Then the tree
  /// is 2:1 balanced (leaves sharing a face, edge or corner differ by at most one level; leaves
  /// outside the domain are exempt) and the outside leaves are dropped.
  /// @throw LimitError if more than options.maxLeaves leaves would be needed
  BalancedOctree(const CsgDomain<D>& domain, const LowerBound& gLowerBound, const OctreeOptions& options);

  const std::vector<OctreeLeaf>& leaves() const { return leaves_; }  ///< in Morton order
  const Vec<D>& rootLo() const { return rootLo_; }
  double rootSide() const { return rootSide_; }
  double side(int level) const { return rootSide_ / double(std::uint64_t{1} << level); }
  AABB<D> leafBox(const OctreeLeaf& leaf) const;
  /// Box of the node at `level` with integer coordinates c.
  AABB<D> nodeBox(int level, const ICoord<D>& c) const;
  /// Index of the kept leaf containing x, or -1 (outside the kept leaves).
  long findLeaf(const Vec<D>& x) const;
  /// Leaves at kMaxTreeLevel that the split rule would still have split (0 normally).
  std::uint64_t unresolvedLeaves() const { return unresolved_; }
  /// Leaves created by the balance step (beyond those the split rule made).
  std::uint64_t balanceSplits() const { return balanceSplits_; }
  int depth() const { return depth_; }

 private:
  Vec<D> rootLo_;
  double rootSide_ = 1;
  std::vector<OctreeLeaf> leaves_;
  std::uint64_t unresolved_ = 0;
  std::uint64_t balanceSplits_ = 0;
  int depth_ = 0;
};

}  // namespace wellspaced
