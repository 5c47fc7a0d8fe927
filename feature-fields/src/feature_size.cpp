/// @file feature_size.cpp
/// @brief The `feature_size` node: max(size, lfs^(x)), lfs^ the lower grading-Lipschitz envelope
///        of fraction * lfs on the lattice of the domain's local feature size estimate
///        (estimateFeatureSize), interpolated trilinearly, with per-block statistics of the
///        interpolant for sound box bounds and local Lipschitz constants (see spacing_field.h).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "node_support.h"
#include "wellspaced/csg/voxelize.h"
#include "wellspaced/fields/spacing_field.h"

namespace wellspaced {

namespace {

using detail::kSlack;
using detail::num;
using Index = std::array<int, 3>;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSide = FeatureSizeLattice::kBlockSide;
constexpr int kPoints = FeatureSizeLattice::kBlockPoints;
/// Boxes meeting at most this many cells are bounded cell by cell, larger ones by blocks.
constexpr double kDirectCells = 64;
/// The chamfer sweeps stop at their fixed point; two rounds reach it on a full box, the gaps of
/// unstored blocks can ask for a few more. A safe cap: the statistics are exact either way.
constexpr int kMaxSweepRounds = 32;
/// Lattice coordinates beyond this read the background (and stay clear of int overflow).
constexpr double kFar = 1e9;

/// Bounds of the interpolant over some cells: of its values and of its gradient's norm.
struct CellStats {
  double lo = kInf, hi = -kInf, slope = 0;
  void merge(const CellStats& o) {
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
    slope = std::max(slope, o.slope);
  }
};

/// The statistics of one cell from its corner values (bit k of the corner index: +1 along k).
/// The largest gradient norm of the trilinear interpolant is attained at a corner (each partial
/// derivative is affine along every axis, so the squared norm is convex along each), where the
/// partials are the differences along the corner's edges over h.
CellStats cellFromCorners(const std::array<double, 8>& c, double invH) {
  CellStats s;
  double g2 = 0;
  for (int m = 0; m < 8; ++m) {
    s.lo = std::min(s.lo, c[std::size_t(m)]);
    s.hi = std::max(s.hi, c[std::size_t(m)]);
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = c[std::size_t(m | (1 << k))] - c[std::size_t(m & ~(1 << k))];
      sum += d * d;
    }
    g2 = std::max(g2, sum);
  }
  s.slope = std::sqrt(g2) * invH;
  return s;
}

int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

/// The node's lattice: the graded envelope on the estimate's stored blocks, the background
/// min(fraction, grading) * reach everywhere else, and per-block statistics of its interpolant
/// (blocks of 8^3 cells by their lowest corner, then levels merging 2^3 entries).
class GradedLattice {
 public:
  GradedLattice(const FeatureSizeLattice& lfs, double fraction, double grading)
      : grid_(lfs), h_(lfs.voxelSize), invH_(1 / lfs.voxelSize) {
    background_ = float(std::min(fraction, grading) * lfs.reach);
    for (auto& block : grid_.blocks)
      for (float& v : block) v = std::min(float(fraction * v), background_);
    envelope(grading);
    buildStatistics();
  }

  double value(const Vec<3>& x) const {
    Index i;
    double f[3];
    for (int k = 0; k < 3; ++k) {
      const double t = x[k] * invH_;
      if (!(std::abs(t) < kFar)) return background_;
      const double fl = std::floor(t);
      i[k] = int(fl);
      f[k] = t - fl;
    }
    std::array<double, 8> c;
    corners(i, c);
    const double x0 = c[0] + f[0] * (c[1] - c[0]), x1 = c[2] + f[0] * (c[3] - c[2]);
    const double x2 = c[4] + f[0] * (c[5] - c[4]), x3 = c[6] + f[0] * (c[7] - c[6]);
    const double y0 = x0 + f[1] * (x1 - x0), y1 = x2 + f[1] * (x3 - x2);
    return y0 + f[2] * (y1 - y0);
  }

  /// The statistics of the cells the box meets (widened by a hair so that rounding cannot miss
  /// a cell it touches).
  CellStats stats(const AABB<3>& box) const {
    Index lo, hi;
    double cells = 1;
    for (int k = 0; k < 3; ++k) {
      const double a = box.lo[k] * invH_, b = box.hi[k] * invH_;
      if (!(std::abs(a) < kFar && std::abs(b) < kFar)) return levels_.back().front();  // all of space
      lo[k] = int(std::floor(a - 1e-6));
      hi[k] = int(std::floor(b + 1e-6));
      cells *= double(hi[k]) - lo[k] + 1;
    }
    CellStats r;
    if (cells <= kDirectCells) {
      for (int z = lo[2]; z <= hi[2]; ++z)
        for (int y = lo[1]; y <= hi[1]; ++y)
          for (int x = lo[0]; x <= hi[0]; ++x) {
            std::array<double, 8> c;
            corners({x, y, z}, c);
            r.merge(cellFromCorners(c, invH_));
          }
      return r;
    }
    // Blocks of level 0 hold the cells whose lowest corner is in them; entry 0 is block
    // firstBlock - 1, whose cells reach into the box's first block. Cells beyond the entries are
    // all background, with slope 0: clamping to the edge entries is enough, since those (when
    // not background themselves) hold cells with a corner beyond the stored blocks.
    Index blo, bhi;
    for (int k = 0; k < 3; ++k) {
      const int last = dims_[0][std::size_t(k)] - 1;
      blo[k] = std::min(std::max(floorDiv(lo[k], kSide) - (grid_.firstBlock[k] - 1), 0), last);
      bhi[k] = std::min(std::max(floorDiv(hi[k], kSide) - (grid_.firstBlock[k] - 1), 0), last);
    }
    std::size_t level = 0;
    while (level + 1 < levels_.size()) {
      bool fits = true;
      for (int k = 0; k < 3; ++k) fits = fits && bhi[k] - blo[k] <= 1;
      if (fits) break;
      for (int k = 0; k < 3; ++k) {
        blo[k] /= 2;
        bhi[k] /= 2;
      }
      ++level;
    }
    const Index& d = dims_[level];
    for (int z = blo[2]; z <= bhi[2]; ++z)
      for (int y = blo[1]; y <= bhi[1]; ++y)
        for (int x = blo[0]; x <= bhi[0]; ++x)
          r.merge(levels_[level][(std::size_t(z) * std::size_t(d[1]) + std::size_t(y)) * std::size_t(d[0]) +
                                 std::size_t(x)]);
    return r;
  }

 private:
  float at(const Index& i) const {
    int offset = 0;
    const std::int32_t b = grid_.locate(i, offset);
    return b < 0 ? background_ : grid_.blocks[std::size_t(b)][std::size_t(offset)];
  }

  void corners(const Index& i, std::array<double, 8>& c) const {
    for (int m = 0; m < 8; ++m) c[std::size_t(m)] = at({i[0] + (m & 1), i[1] + ((m >> 1) & 1), i[2] + (m >> 2)});
  }

  CellStats backgroundStats() const { return {background_, background_, 0}; }

  /// Chamfer sweeps to the fixed point: every stored point ends at most grading * (path length)
  /// above each stored neighbour. Sequential raster order, hence deterministic.
  void envelope(double grading) {
    struct Step {
      Index d;
      int delta;  ///< offset within a block
      float weight;
    };
    std::vector<Step> before;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dz < 0 || (dz == 0 && (dy < 0 || (dy == 0 && dx < 0))))
            before.push_back({{dx, dy, dz}, (dz * kSide + dy) * kSide + dx,
                              float(grading * h_ * std::sqrt(double(dx * dx + dy * dy + dz * dz)))});
    bool changed = true;
    for (int round = 0; round < kMaxSweepRounds && changed; ++round) {
      changed = false;
      for (const int sign : {1, -1}) {
        grid_.sweep(sign > 0, [&](std::int32_t b, int offset, const Index&, const FeatureSizeLattice::Neighbours& around) {
          FeatureSizeLattice::Block& block = grid_.blocks[std::size_t(b)];
          float& v = block[std::size_t(offset)];
          float best = v;
          if (around.inner()) {
            for (const Step& s : before) best = std::min(best, block[std::size_t(offset + sign * s.delta)] + s.weight);
          } else {
            for (const Step& s : before) {
              int no = 0;
              const std::int32_t nb = around(sign * s.d[0], sign * s.d[1], sign * s.d[2], no);
              if (nb >= 0) best = std::min(best, grid_.blocks[std::size_t(nb)][std::size_t(no)] + s.weight);
            }
          }
          if (best < v) {
            v = best;
            changed = true;
          }
        });
      }
    }
  }

  /// Level 0: one entry per block from firstBlock - 1 on (the cells whose lowest corner is in
  /// it); a block none of whose cells reaches a stored point holds the background.
  void buildStatistics() {
    Index d0;
    for (int k = 0; k < 3; ++k) d0[k] = grid_.blockCounts[k] + 1;
    std::vector<CellStats> level0(std::size_t(d0[0]) * std::size_t(d0[1]) * std::size_t(d0[2]), backgroundStats());
    auto stored = [&](const Index& block) {  // block in the estimate's coordinates
      for (int k = 0; k < 3; ++k)
        if (block[k] < 0 || block[k] >= grid_.blockCounts[k]) return false;
      return grid_.blockIndex[(std::size_t(block[2]) * std::size_t(grid_.blockCounts[1]) + std::size_t(block[1])) *
                                  std::size_t(grid_.blockCounts[0]) + std::size_t(block[0])] >= 0;
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, d0[2]), [&](const tbb::blocked_range<int>& r) {
      std::vector<double> local(std::size_t((kSide + 1) * (kSide + 1) * (kSide + 1)));
      for (int bz = r.begin(); bz != r.end(); ++bz)
        for (int by = 0; by < d0[1]; ++by)
          for (int bx = 0; bx < d0[0]; ++bx) {
            const Index block{bx - 1, by - 1, bz - 1};
            bool reaches = false;
            for (int m = 0; m < 8 && !reaches; ++m)
              reaches = stored({block[0] + (m & 1), block[1] + ((m >> 1) & 1), block[2] + (m >> 2)});
            if (!reaches) continue;
            const Index origin{(grid_.firstBlock[0] + block[0]) * kSide, (grid_.firstBlock[1] + block[1]) * kSide,
                               (grid_.firstBlock[2] + block[2]) * kSide};
            constexpr int n = kSide + 1;
            for (int z = 0; z < n; ++z)
              for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x)
                  local[std::size_t((z * n + y) * n + x)] = at({origin[0] + x, origin[1] + y, origin[2] + z});
            CellStats s;
            std::array<double, 8> c;
            for (int z = 0; z < kSide; ++z)
              for (int y = 0; y < kSide; ++y)
                for (int x = 0; x < kSide; ++x) {
                  for (int m = 0; m < 8; ++m)
                    c[std::size_t(m)] = local[std::size_t(((z + (m >> 2)) * n + y + ((m >> 1) & 1)) * n + x + (m & 1))];
                  s.merge(cellFromCorners(c, invH_));
                }
            level0[(std::size_t(bz) * std::size_t(d0[1]) + std::size_t(by)) * std::size_t(d0[0]) + std::size_t(bx)] = s;
          }
    });
    levels_.push_back(std::move(level0));
    dims_.push_back(d0);
    while (true) {
      const Index fine = dims_.back();
      if (fine[0] == 1 && fine[1] == 1 && fine[2] == 1) break;
      Index coarse;
      for (int k = 0; k < 3; ++k) coarse[k] = (fine[k] + 1) / 2;
      std::vector<CellStats> next(std::size_t(coarse[0]) * std::size_t(coarse[1]) * std::size_t(coarse[2]));
      const std::vector<CellStats>& f = levels_.back();
      for (int z = 0; z < fine[2]; ++z)
        for (int y = 0; y < fine[1]; ++y)
          for (int x = 0; x < fine[0]; ++x)
            next[(std::size_t(z / 2) * std::size_t(coarse[1]) + std::size_t(y / 2)) * std::size_t(coarse[0]) +
                 std::size_t(x / 2)]
                .merge(f[(std::size_t(z) * std::size_t(fine[1]) + std::size_t(y)) * std::size_t(fine[0]) + std::size_t(x)]);
      levels_.push_back(std::move(next));
      dims_.push_back(coarse);
    }
  }

  FeatureSizeLattice grid_;  ///< the estimate's layout, holding the graded envelope
  double h_, invH_;
  float background_ = 0;
  std::vector<std::vector<CellStats>> levels_;
  std::vector<Index> dims_;
};

class FeatureSizeNode final : public detail::LeafNode<3> {
 public:
  FeatureSizeNode(double size, double fraction, double grading)
      : size_(size), fraction_(fraction), grading_(grading) {}

  double value(const Vec<3>& x) const override {
    if (!grid_) throw std::logic_error("feature_size feature evaluated before bindFeatureSize");
    return std::max(size_, grid_->value(x));
  }
  Interval bounds(const AABB<3>& box) const override {
    if (!grid_) return {size_, kInf};
    const CellStats s = grid_->stats(box);
    return {std::max(size_, s.lo * (1 - kSlack)), std::max(size_, s.hi * (1 + kSlack))};
  }
  /// The interpolant's largest gradient over the cells the box meets, or 0 where the term is
  /// provably its size.
  double lipschitz(const AABB<3>& box) const override {
    if (!grid_) return kInf;
    const CellStats s = grid_->stats(box);
    return s.hi * (1 + kSlack) <= size_ ? 0.0 : s.slope * (1 + kSlack);
  }
  /// The value is at least min(fraction, grading) * dist(x, boundary), which decides it only
  /// where that is below cap.
  double boundaryReach(const AABB<3>&, double cap) const override {
    const double slope = std::min(fraction_, grading_);
    if (slope == 0) return 0;  // grading 0: the envelope is clamped to 0, the value is the size
    if (std::isinf(cap)) return kInf;
    if (size_ >= cap) return 0;
    return cap / slope;
  }
  bool usesFeatureSize() const override { return true; }
  void bindFeatureSize(const std::shared_ptr<const FeatureSizeLattice>& lfs) override {
    grid_ = lfs ? std::make_shared<const GradedLattice>(*lfs, fraction_, grading_) : nullptr;
  }
  double featureSizeFloor() const override { return size_ / fraction_; }
  std::string describe() const override {
    return "feature_size(size " + num(size_) + ", fraction " + num(fraction_) + ", grading " + num(grading_) + ")";
  }

 private:
  double size_, fraction_, grading_;
  std::shared_ptr<const GradedLattice> grid_;
};

}  // namespace

FieldPtr<3> makeFeatureSizeField(double size, double fraction, double grading) {
  if (!(size > 0) || !std::isfinite(size))
    throw std::invalid_argument("size must be positive and finite, got " + num(size));
  if (!(fraction > 0 && fraction <= 1))
    throw std::invalid_argument("fraction must be in (0, 1], got " + num(fraction));
  if (!(grading >= 0) || !std::isfinite(grading))
    throw std::invalid_argument("grading must be non-negative and finite, got " + num(grading));
  return std::make_unique<FeatureSizeNode>(size, fraction, grading);
}

}  // namespace wellspaced
