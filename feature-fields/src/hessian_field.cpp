/// @file hessian_field.cpp
/// @brief The `hessian` node: h = clamp(c / sqrt|lambda|max(H u), h_min, h_max) on a lattice, its
///        exact lower Lipschitz envelope at the lattice points, multilinear interpolation, and a
///        pyramid of per-cell bounds for sound box bounds and local Lipschitz constants. Also the
///        expression sampler (muparser), evaluated once on the lattice: muparser is not
///        thread-safe, the node's queries are.
#include <Eigen/Eigenvalues>
#include <muParser.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "cone_envelope.h"
#include "node_support.h"
#include "wellspaced/fields/data_fields.h"

namespace wellspaced {

namespace {


using detail::kSlack;
using detail::num;
using detail::vec;

/// Visit every multi-index of a box of dims (first coordinate fastest).
template <int D, class F>
void forEachIndex(const std::array<int, D>& dims, F&& f) {
  std::array<int, D> i{};
  while (true) {
    f(i);
    int k = 0;
    while (k < D && ++i[k] == dims[k]) i[k++] = 0;
    if (k == D) return;
  }
}

/// The eigenvalue of largest magnitude of the symmetric matrix H.
template <int D>
double spectralRadius(const Eigen::Matrix<double, D, D>& h) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> solver;
  solver.computeDirect(h, Eigen::EigenvaluesOnly);
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

/// Per-cell facts of the interpolant: bounds of its values and of its gradient's norm.
struct CellStats {
  double lo, hi, lip;
  void merge(const CellStats& o) {
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
    lip = std::max(lip, o.lip);
  }
};

/// Cell statistics and their coarser levels: level l + 1 merges 2^D blocks of level l, so a box
/// query reads at most 2^D entries of the finest level whose blocks it spans at most two of.
template <int D>
class CellPyramid {
 public:
  CellPyramid(std::vector<CellStats> cells, const std::array<int, D>& dims) {
    levels_.push_back(std::move(cells));
    dims_.push_back(dims);
    while (true) {
      const std::array<int, D>& fine = dims_.back();
      bool single = true;
      std::array<int, D> coarse;
      for (int k = 0; k < D; ++k) {
        coarse[k] = (fine[k] + 1) / 2;
        single = single && fine[k] == 1;
      }
      if (single) break;
      std::vector<CellStats> next(product(coarse), CellStats{std::numeric_limits<double>::infinity(), 0, 0});
      const std::vector<CellStats>& f = levels_.back();
      forEachIndex<D>(fine, [&](const std::array<int, D>& i) {
        std::array<int, D> c;
        for (int k = 0; k < D; ++k) c[k] = i[k] / 2;
        next[flat(c, coarse)].merge(f[flat(i, fine)]);
      });
      levels_.push_back(std::move(next));
      dims_.push_back(coarse);
    }
  }

  /// Merged statistics of the cells lo..hi (inclusive, level-0 indices).
  CellStats query(std::array<int, D> lo, std::array<int, D> hi) const {
    std::size_t level = 0;
    while (level + 1 < levels_.size()) {
      bool fits = true;
      for (int k = 0; k < D; ++k) fits = fits && hi[k] - lo[k] <= 1;
      if (fits) break;
      for (int k = 0; k < D; ++k) {
        lo[k] /= 2;
        hi[k] /= 2;
      }
      ++level;
    }
    CellStats r{std::numeric_limits<double>::infinity(), 0, 0};
    std::array<int, D> span;
    for (int k = 0; k < D; ++k) span[k] = hi[k] - lo[k] + 1;
    forEachIndex<D>(span, [&](const std::array<int, D>& o) {
      std::array<int, D> i;
      for (int k = 0; k < D; ++k) i[k] = lo[k] + o[k];
      r.merge(levels_[level][flat(i, dims_[level])]);
    });
    return r;
  }

 private:
  static std::size_t product(const std::array<int, D>& d) {
    std::size_t n = 1;
    for (int k = 0; k < D; ++k) n *= std::size_t(d[k]);
    return n;
  }
  static std::size_t flat(const std::array<int, D>& i, const std::array<int, D>& d) {
    std::size_t r = 0;
    for (int k = D - 1; k >= 0; --k) r = r * std::size_t(d[k]) + std::size_t(i[k]);
    return r;
  }
  std::vector<std::vector<CellStats>> levels_;
  std::vector<std::array<int, D>> dims_;
};

/// h = clamp(c / sqrt|lambda|max, hMin, hMax) at the inner points of u (all but the outer layer).
template <int D>
ScalarLattice<D> rawSpacing(const ScalarLattice<D>& u, const HessianSpacing& p) {
  ScalarLattice<D> h;
  h.spacing = u.spacing;
  for (int k = 0; k < D; ++k) {
    h.origin[k] = u.origin[k] + u.spacing;
    h.dims[k] = u.dims[k] - 2;
  }
  h.values.resize(h.size());
  const double inv2 = 1 / (u.spacing * u.spacing);
  forEachIndex<D>(h.dims, [&](const std::array<int, D>& i) {
    std::array<int, D> c;
    for (int k = 0; k < D; ++k) c[k] = i[k] + 1;
    auto at = [&](int a, int da, int b, int db) {  // u at c + da e_a + db e_b
      std::array<int, D> j = c;
      j[a] += da;
      j[b] += db;
      return u.values[u.index(j)];
    };
    const double center = u.values[u.index(c)];
    Eigen::Matrix<double, D, D> hessian;
    for (int a = 0; a < D; ++a) {
      hessian(a, a) = (at(a, 1, a, 0) - 2 * center + at(a, -1, a, 0)) * inv2;
      for (int b = a + 1; b < D; ++b) {
        hessian(a, b) = hessian(b, a) =
            (at(a, 1, b, 1) - at(a, 1, b, -1) - at(a, -1, b, 1) + at(a, -1, b, -1)) * 0.25 * inv2;
      }
    }
    const double lambda = spectralRadius<D>(hessian);
    const double v = lambda > 0 ? p.c / std::sqrt(lambda) : p.hMax;
    h.values[h.index(i)] = std::min(std::max(v, p.hMin), p.hMax);
  });
  return h;
}

/// The exact envelope min_j (h_j + grading ||x_i - x_j||) at every lattice point. Sites with an
/// axis neighbour k such that h_k + grading * spacing < h_j are dropped first: following such
/// neighbours, h strictly decreases, so a kept site dominates each dropped one (the lattice path
/// is at least as long as the straight distance) and the envelope is unchanged.
template <int D>
std::vector<double> envelopeAtPoints(const ScalarLattice<D>& h, double grading) {
  std::vector<Vec<D>> sites;
  std::vector<double> heights;
  const double step = grading * h.spacing;
  forEachIndex<D>(h.dims, [&](const std::array<int, D>& i) {
    const double v = h.values[h.index(i)];
    for (int k = 0; k < D; ++k)
      for (int d : {-1, 1}) {
        std::array<int, D> j = i;
        j[k] += d;
        if (j[k] < 0 || j[k] >= h.dims[k]) continue;
        if (h.values[h.index(j)] + step < v) return;
      }
    sites.push_back(h.point(i));
    heights.push_back(v);
  });
  const detail::ConeEnvelope<D> envelope(std::move(sites), std::move(heights), grading);
  std::vector<double> out(h.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, h.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t n = r.begin(); n != r.end(); ++n) {
      std::array<int, D> i;
      std::size_t rest = n;
      for (int k = 0; k < D; ++k) {
        i[k] = int(rest % std::size_t(h.dims[k]));
        rest /= std::size_t(h.dims[k]);
      }
      out[n] = std::min(envelope.value(h.point(i)), h.values[n]);
    }
  });
  return out;
}

template <int D>
class HessianNode final : public detail::LeafNode<D> {
 public:
  HessianNode(ScalarLattice<D> values, std::string description)
      : v_(std::move(values)), pyramid_(cellStats(v_), cellDims(v_)), description_(std::move(description)) {}

  double value(const Vec<D>& x) const override {
    std::array<int, D> i;
    std::array<double, D> f;
    for (int k = 0; k < D; ++k) {
      const double t = std::min(std::max((x[k] - v_.origin[k]) / v_.spacing, 0.0), double(v_.dims[k] - 1));
      i[k] = std::min(int(t), v_.dims[k] - 2);
      f[k] = t - i[k];
    }
    double sum = 0;
    for (int m = 0; m < (1 << D); ++m) {
      std::array<int, D> j = i;
      double w = 1;
      for (int k = 0; k < D; ++k) {
        const bool upper = (m >> k) & 1;
        j[k] += upper;
        w *= upper ? f[k] : 1 - f[k];
      }
      sum += w * v_.values[v_.index(j)];
    }
    return sum;
  }
  Interval bounds(const AABB<D>& box) const override {
    const CellStats s = cellsOf(box);
    return {s.lo * (1 - kSlack), s.hi * (1 + kSlack)};
  }
  double lipschitz(const AABB<D>& box) const override { return cellsOf(box).lip * (1 + kSlack); }
  std::string describe() const override { return description_; }

 private:
  static std::array<int, D> cellDims(const ScalarLattice<D>& v) {
    std::array<int, D> d;
    for (int k = 0; k < D; ++k) d[k] = v.dims[k] - 1;
    return d;
  }
  /// Per cell: the corner values bound the multilinear interpolant, and its largest gradient
  /// norm is attained at a corner (each partial derivative is affine along every axis, so the
  /// squared norm is convex along each axis), where the partials are the differences along the
  /// corner's edges over the spacing.
  static std::vector<CellStats> cellStats(const ScalarLattice<D>& v) {
    const std::array<int, D> dims = cellDims(v);
    std::vector<CellStats> cells;
    cells.reserve(v.size());
    std::array<double, 1 << D> corner;
    forEachIndex<D>(dims, [&](const std::array<int, D>& c) {
      CellStats s{std::numeric_limits<double>::infinity(), 0, 0};
      for (int m = 0; m < (1 << D); ++m) {
        std::array<int, D> j = c;
        for (int k = 0; k < D; ++k) j[k] += (m >> k) & 1;
        corner[m] = v.values[v.index(j)];
        s.lo = std::min(s.lo, corner[m]);
        s.hi = std::max(s.hi, corner[m]);
      }
      double g2 = 0;
      for (int m = 0; m < (1 << D); ++m) {
        double sum = 0;
        for (int k = 0; k < D; ++k) {
          const double d = corner[m | (1 << k)] - corner[m & ~(1 << k)];
          sum += d * d;
        }
        g2 = std::max(g2, sum);
      }
      s.lip = std::sqrt(g2) / v.spacing;
      cells.push_back(s);
    });
    return cells;
  }
  /// The statistics of the cells that the box, clamped to the lattice, meets (widened by a hair
  /// so that rounding cannot miss a cell the box touches).
  CellStats cellsOf(const AABB<D>& box) const {
    std::array<int, D> lo, hi;
    for (int k = 0; k < D; ++k) {
      const int last = v_.dims[k] - 2;
      auto cell = [&](double x, double nudge) {
        const double t = (x - v_.origin[k]) / v_.spacing + nudge;
        return t <= 0 ? 0 : t >= last ? last : int(t);
      };
      lo[k] = cell(box.lo[k], -1e-9);
      hi[k] = cell(box.hi[k], 1e-9);
    }
    return pyramid_.query(lo, hi);
  }

  ScalarLattice<D> v_;
  CellPyramid<D> pyramid_;
  std::string description_;
};

}  // namespace

template <int D>
ScalarLattice<D> sampleExpression(const std::string& expression, const AABB<D>& region, int resolution) {
  if (resolution < 2) throw std::invalid_argument("resolution must be at least 2, got " + std::to_string(resolution));
  if (region.empty() || !(region.maxExtent() > 0)) throw std::invalid_argument("the region must not be empty");
  ScalarLattice<D> u;
  u.spacing = region.maxExtent() / resolution;
  double points = 1;
  for (int k = 0; k < D; ++k) {
    // Inner points cover [lo, lo + spacing (n - 1)] >= the region; one more on each side.
    const int inner = int(std::ceil((region.hi[k] - region.lo[k]) / u.spacing - 1e-9)) + 1;
    u.dims[k] = inner + 2;
    u.origin[k] = region.lo[k] - u.spacing;
    points *= u.dims[k];
  }
  if (points > double(kMaxLatticePoints))
    throw std::invalid_argument("the lattice would have " + std::to_string(std::uint64_t(points)) + " points, more than the limit " +
                                std::to_string(kMaxLatticePoints));
  u.values.resize(u.size());
  double xyz[3] = {0, 0, 0};
  try {
    mu::Parser parser;
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < D; ++k) parser.DefineVar(names[k], &xyz[k]);
    parser.SetExpr(expression);
    forEachIndex<D>(u.dims, [&](const std::array<int, D>& i) {
      const Vec<D> x = u.point(i);
      for (int k = 0; k < D; ++k) xyz[k] = x[k];
      const double v = parser.Eval();
      if (!std::isfinite(v))
        throw std::invalid_argument("u is not finite at " + vec(x) + ": got " + (std::isnan(v) ? "NaN" : num(v)));
      u.values[u.index(i)] = v;
    });
  } catch (const mu::Parser::exception_type& e) {
    throw std::invalid_argument(std::string("expected an expression in ") + (D == 3 ? "x, y, z" : "x, y") + ", got \"" +
                                expression + "\" (" + e.GetMsg() + ")");
  }
  return u;
}

template <int D>
FieldPtr<D> makeHessianField(const ScalarLattice<D>& u, const HessianSpacing& p, const std::string& source) {
  for (int k = 0; k < D; ++k)
    if (u.dims[k] < 4) throw std::invalid_argument("the lattice of u needs at least 4 points along every axis");
  if (u.values.size() != u.size() || !(u.spacing > 0)) throw std::invalid_argument("malformed lattice of u");
  if (!(p.c > 0) || !std::isfinite(p.c)) throw std::invalid_argument("c must be positive and finite, got " + num(p.c));
  if (!(p.hMin > 0) || !std::isfinite(p.hMin))
    throw std::invalid_argument("h_min must be positive and finite, got " + num(p.hMin));
  if (!(p.hMax >= p.hMin) || !std::isfinite(p.hMax))
    throw std::invalid_argument("h_max must be finite and at least h_min, got " + num(p.hMax));
  if (!(p.grading >= 0) || !std::isfinite(p.grading))
    throw std::invalid_argument("grading must be non-negative and finite, got " + num(p.grading));
  ScalarLattice<D> h = rawSpacing(u, p);
  h.values = envelopeAtPoints(h, p.grading);
  std::string dims;
  for (int k = 0; k < D; ++k) dims += (k ? "x" : "") + std::to_string(h.dims[k]);
  const std::string description = "hessian(" + source + ", c " + num(p.c) + ", h_min " + num(p.hMin) + ", h_max " +
                                  num(p.hMax) + ", grading " + num(p.grading) + ", lattice " + dims + " from " +
                                  vec(h.origin) + " step " + num(h.spacing) + ")";
  return std::make_unique<HessianNode<D>>(std::move(h), description);
}

template ScalarLattice<2> sampleExpression<2>(const std::string&, const AABB<2>&, int);
template ScalarLattice<3> sampleExpression<3>(const std::string&, const AABB<3>&, int);
template FieldPtr<2> makeHessianField<2>(const ScalarLattice<2>&, const HessianSpacing&, const std::string&);
template FieldPtr<3> makeHessianField<3>(const ScalarLattice<3>&, const HessianSpacing&, const std::string&);

}  // namespace wellspaced
