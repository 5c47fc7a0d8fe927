/// @file octree.h
/// @brief A 2:1-balanced hierarchical tree (quadtree in 2D, octree in 3D) whose leaf sizes track
///        a spacing function g, with the leaves fully outside the domain dropped; built level by
///        level in parallel on sorted (linear) node lists, optionally for one block at a time.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "wellspaced/csg/csg_tree.h"
#include "wellspaced/csg/vec.h"
#include "wellspaced/errors.h"
#include "wellspaced/fields/spacing_field.h"
#include "wellspaced/generator/huge_pages.h"
#include "wellspaced/generator/morton.h"

namespace wellspaced {

struct OctreeOptions {
  int oversampling = 2;            ///< L: a leaf of side s is split while min g over it < sqrt(D) s / L
  std::uint64_t maxLeaves = 1'000'000'000;  ///< refuse (LimitError) before exceeding this
  int threads = 0;                 ///< 0: all cores (the tree never depends on it)
  /// Build only the leaves inside the node (blockLevel, blockCode: Morton code at that level),
  /// exactly the global tree's leaves there (see BalancedOctree); level 0: the whole tree.
  /// At most coarsestLeafLevel(), so that no leaf is larger than the block.
  int blockLevel = 0;
  std::uint64_t blockCode = 0;
  /// The root cube's side (length units, at least the domain's largest extent); 0: octreeRootSide
  /// for a tree of a field, the domain's largest extent for a tree of a lower bound.
  double rootSide = 0;
};

/// @brief The side of the root cube (at domain.bounds().lo) of the tree of g = scale * field: the
/// domain's largest extent E, enlarged by a factor in [1, 2) so that the leaves where most
/// candidates would be fill kLeafFill of their split threshold: side = kLeafFill * L * g* /
/// sqrt(D) times a power of two. g* is g's lower bound over the domain's box (where g is constant
/// over it, or no alignment predicts a tenth fewer candidates), else the class of g, among the
/// four that carry the most seeds modulo factors of two, whose alignment the field's bounds at
/// samples over the domain predict to need the fewest candidates, a leaf where g is constant
/// counted at kLeafFill at most (alignedSpacing in octree.cpp).
/// The leaves' fill depends on where the spacing falls between powers of two: anywhere in
/// (1/2, 1], i.e. from 9.9 to 79 candidates per seed at L = 2 in 3D (measured 9.9 at fill 1, 14.5
/// at 0.87, 17.5 at 0.81, 20.9 at 0.75), and the quality with it: radius-edge p99 / max 1.103 /
/// 1.388 at 9.9 candidates per seed, 1.072 / 1.276 at 16.5. A fill of 0.9 gives about 13.6 per
/// seed. Aligned on the smallest g, bench/run's graded scene (most seeds at g = 0.01 and 0.02,
/// the smallest 0.002) filled 0.72 there: 20.7 candidates per seed and 818k leaves, against 12.8
/// and 488k aligned on 0.01.
/// E itself where g_min is not positive and finite or a leaf of that side would cover the domain.
/// Unless g is constant, evaluates g at 16^3 (2D: 64^2) points and its bounds over about 5 times
/// as many cubes: callers compute it once per generation.
/// @param threads the evaluations' threads (0: all cores; the side never depends on it)
template <int D>
double octreeRootSide(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale, int oversampling,
                      int threads = 0);

/// A leaf, identified by its level and the Morton code of its lower corner at kMaxTreeLevel;
/// 8 bytes (the leaves are the tree's memory).
struct OctreeLeaf {
  std::uint64_t code : 3 * kMaxTreeLevel;
  std::uint64_t level : 5;
  std::uint64_t inside : 1;  ///< provably inside the domain (no membership test needed for its points)
};
static_assert(sizeof(OctreeLeaf) == 8, "an octree leaf packs into 64 bits");

/// A tree's leaves: sized without zeroing, then written by the threads in parallel (measured, the
/// 10^6 cube with 2 threads, 8 interleaved runs, medians: the octree phase 18.6 -> 14.7 ms).
using OctreeLeaves = std::vector<OctreeLeaf, DefaultInitAllocator<OctreeLeaf>>;

/// What a build did (counts are of the build: with a block, of the block and its halo).
struct OctreeStats {
  std::uint64_t leaves = 0;            ///< kept leaves (inside or crossing the domain)
  std::uint64_t internalNodes = 0;     ///< split nodes, the balance's included
  std::uint64_t balanceNodes = 0;      ///< nodes split by the 2:1 balance only
  std::uint64_t balanceSplits = 0;     ///< leaves created by the balance: balanceNodes * (2^D - 1)
  std::uint64_t unresolvedLeaves = 0;  ///< leaves at kMaxTreeLevel the split rule would still split
  std::uint64_t boundEvaluations = 0;  ///< calls of the bound of g (uniform blocks need none)
  std::uint64_t forcedSplits = 0;      ///< nodes split because an ancestor's upper bound proved it
  std::uint64_t classifications = 0;   ///< box classifications against the domain
  /// Of balanceSplits and unresolvedLeaves, those inside the block (all for a whole tree): a
  /// block's are the global tree's there, so the sums over a partition into blocks are the
  /// global counts.
  std::uint64_t blockBalanceSplits = 0;
  std::uint64_t blockUnresolvedLeaves = 0;
  int depth = 0;                       ///< deepest leaf level
  int shallowestLeafLevel = 0;         ///< the level of the largest leaves
  int coarsestLeafLevel = 0;           ///< every leaf is at this level or deeper
  double secondsSplit = 0;             ///< the split rule (bounds and classification)
  double secondsBalance = 0;
  double secondsLeaves = 0;            ///< writing the leaves in Morton order
};

/// @brief The tree. Definitions (every node is a cube at a level l with side rootSide / 2^l):
/// - class(node): the domain's box classification, inherited from the parent when the parent is
///   Inside or Outside (a hierarchy of the same sound classification, so children of an Inside
///   node need no test);
/// - split rule: a node that is not Outside is split while a sound lower bound of g over it is
///   below sqrt(D) s / L (each of its L^D cells then has a diameter <= g anywhere in it);
/// - 2:1 balance: the least set of split nodes containing the split rule's and closed under:
///   for a split node n at level k >= 1, each child A of n that is not Outside and each cell C of
///   level k + 1 sharing a face, edge or corner with A, the level-(k-1) node containing C is split
///   unless it is Outside (and the parent of a split node is split). Leaves that touch and are
///   not Outside then differ by at most one level;
/// - the leaves: children of split nodes that are neither split nor Outside, in Morton order.
/// The rules are unary (each consequence follows from one split node), so the balanced set is
/// unique, the same for any evaluation order or thread count, and local: a balance-split node at
/// level j shares a face, edge or corner with (or is) the level-j ancestor of the rule-split
/// node it follows from. That is what makes a block build (OctreeOptions::blockLevel) exact.
template <int D>
class BalancedOctree {
 public:
  /// Sound lower bound of g over a closed box.
  using LowerBound = std::function<double(const AABB<D>&)>;

  /// @brief Build the tree of g = scale * field over the cube of side options.rootSide (default
  /// octreeRootSide) at domain.bounds().lo. The field's sound bounds [lo, hi] over a node decide its whole subtree where
  /// they can: levels whose threshold exceeds hi split without evaluation, and when lo reaches the
  /// threshold of the first other level, the nodes there are leaves (uniform blocks). This equals
  /// the per-node rule when the bounds are inclusion-monotone (a sub-box's lo is no lower), as the
  /// formula's bounds are; otherwise it is still sound (g >= lo over the block).
  /// @param scale the factor of the spacing (> 0)
  /// @throw LimitError if more than options.maxLeaves leaves would be needed
  /// @throw std::invalid_argument if options.blockLevel is above coarsestLeafLevel() or the block
  ///        code is not a node of that level, or options.rootSide is below the domain's extent
  BalancedOctree(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                 const OctreeOptions& options);
  /// @brief The same with only a lower bound of g, evaluated at every node (no uniform blocks).
  /// @throw LimitError, std::invalid_argument as above
  BalancedOctree(const CsgDomain<D>& domain, const LowerBound& gLowerBound, const OctreeOptions& options);

  const OctreeLeaves& leaves() const { return leaves_; }  ///< in Morton order
  const Vec<D>& rootLo() const { return rootLo_; }
  double rootSide() const { return rootSide_; }
  double side(int level) const { return rootSide_ / double(std::uint64_t{1} << level); }
  AABB<D> leafBox(const OctreeLeaf& leaf) const;
  /// Box of the node at `level` with integer coordinates c.
  AABB<D> nodeBox(int level, const ICoord<D>& c) const;
  /// Index of the kept leaf containing x, or -1 (outside the kept leaves).
  long findLeaf(const Vec<D>& x) const;
  /// Leaves at kMaxTreeLevel that the split rule would still have split (0 normally).
  std::uint64_t unresolvedLeaves() const { return stats_.unresolvedLeaves; }
  /// Leaves created by the balance step (beyond those the split rule made).
  std::uint64_t balanceSplits() const { return stats_.balanceSplits; }
  int depth() const { return stats_.depth; }
  /// The level of the largest leaves (0 for a tree without leaves).
  int shallowestLeafLevel() const { return stats_.shallowestLeafLevel; }
  /// Every leaf is at this level or deeper: g's upper bound over the root box is below the split
  /// threshold of every coarser level. Blocks (OctreeOptions::blockLevel) go up to this level.
  int coarsestLeafLevel() const { return stats_.coarsestLeafLevel; }
  const OctreeStats& stats() const { return stats_; }
  /// @brief coarsestLeafLevel() of the tree of these arguments, without building it (what the
  /// block builds of a streamed generation need to know first).
  /// @param rootSide the tree's root side (octreeRootSide)
  static int coarsestLeafLevel(const CsgDomain<D>& domain, const SpacingField<D>& field, double scale,
                               int oversampling, double rootSide);
  /// The share of its split threshold a leaf fills where g is the spacing the root is aligned on
  /// (see octreeRootSide).
  static constexpr double kLeafFill = 0.9;

 private:
  template <class Bounds>
  void build(const CsgDomain<D>& domain, double rootSide, const Bounds& bounds, bool monotoneBounds,
             const OctreeOptions& options);

  Vec<D> rootLo_;
  double rootSide_ = 1;
  OctreeLeaves leaves_;
  OctreeStats stats_;
};

}  // namespace wellspaced
