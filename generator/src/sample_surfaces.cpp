#include "wellspaced/generator/sample_surfaces.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "candidate_buckets.h"
#include "format_count.h"
#include "sort_distinct_keys.h"
#include "wellspaced/errors.h"
#include "wellspaced/generator/huge_pages.h"
#include "wellspaced/generator/random.h"

namespace wellspaced {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// A primitive surface patch with an exact map from [0, 1]^2: a box face (affine) or a cube face
/// radially projected onto a sphere. (s, t) runs along uAxis and vAxis, the two axes after `axis`.
struct Patch {
  SurfaceId surface;
  const CsgNode<3>* primitive = nullptr;
  bool sphere = false;
  int axis = 0;       ///< the face's normal axis
  double side = 1;    ///< -1 or +1: the face's side along the axis (its outward normal)
  int uAxis = 1, vAxis = 2;
  int index = 0;      ///< position in the patch list
  std::uint64_t key = 0;  ///< primitive id * 6 + face (cube face for spheres): hashed for its cells

  /// The exact surface point at parameters (s, t) in [0, 1]^2.
  Vec<3> point(double s, double t) const {
    if (sphere) {
      const Vec<3> q = cubePoint(s, t);
      return primitive->center + (primitive->radius / norm(q)) * q;
    }
    const AABB<3>& b = primitive->box;
    Vec<3> x;
    x[axis] = side > 0 ? b.hi[axis] : b.lo[axis];
    // min: lo + s (hi - lo) can round past hi.
    x[uAxis] = std::min(b.hi[uAxis], b.lo[uAxis] + s * (b.hi[uAxis] - b.lo[uAxis]));
    x[vAxis] = std::min(b.hi[vAxis], b.lo[vAxis] + t * (b.hi[vAxis] - b.lo[vAxis]));
    return x;
  }
  /// The primitive's outward unit normal at a point x = point(s, t).
  Vec<3> normal(double s, double t) const {
    if (sphere) {
      const Vec<3> q = cubePoint(s, t);
      return (1 / norm(q)) * q;
    }
    Vec<3> n;
    n[axis] = side;
    return n;
  }
  /// The point of the cube face [-1, 1]^3 at parameters (s, t).
  Vec<3> cubePoint(double s, double t) const {
    Vec<3> q;
    q[axis] = side;
    q[uAxis] = -1 + 2 * s;
    q[vAxis] = -1 + 2 * t;
    return q;
  }
  /// Lengths of the parameter axes on the surface before any projection (box: the face's extents;
  /// sphere: the cube face's side 2 times the radius).
  double uLength() const { return sphere ? 2 * primitive->radius : primitive->box.extent()[uAxis]; }
  double vLength() const { return sphere ? 2 * primitive->radius : primitive->box.extent()[vAxis]; }
};

std::vector<Patch> makePatches(const CsgDomain<3>& domain) {
  std::vector<Patch> patches;
  for (const CsgNode<3>* p : domain.primitives())
    for (int face = 0; face < 6; ++face) {
      Patch patch;
      patch.primitive = p;
      patch.sphere = p->op == CsgOp::Sphere;
      patch.surface = {p->primitiveId, patch.sphere ? -1 : face};
      patch.axis = face / 2;
      patch.side = face % 2 ? 1 : -1;
      patch.uAxis = (patch.axis + 1) % 3;
      patch.vAxis = (patch.axis + 2) % 3;
      patch.index = int(patches.size());
      patch.key = std::uint64_t(p->primitiveId) * 6 + std::uint64_t(face);
      // A face of zero area bounds nothing.
      if (!patch.sphere && !(patch.uLength() * patch.vLength() > 0)) continue;
      patches.push_back(patch);
    }
  return patches;
}

/// A cell of a patch's parameter square [s0, s1] x [t0, t1] (dyadic, so exact).
struct Cell {
  double s0 = 0, s1 = 1, t0 = 0, t1 = 1;
  std::uint64_t hash = 0;
  int depth = 0;
  bool clear = false;  ///< wholly on the boundary, by the test of clearOfOtherSurfaces (inherited)
  /// The scaled g over the whole cell when it is clear and the field's bounds over it are tight
  /// (inherited: its subtree needs neither bounds nor values of the field); 0 otherwise.
  double g = 0;
};

/// A box that provably contains the cell's image (grown by `margin` for rounding and the offsets of
/// the two-sided test), and a sound upper bound of the image's diameter.
struct CellImage {
  AABB<3> box;
  double diameter = 0;
};

/// The smallest |y| for y in [a, b].
double smallestMagnitude(double a, double b) { return a <= 0 && b >= 0 ? 0 : std::min(std::abs(a), std::abs(b)); }

/// A sound upper bound of the diameter of the cell's image (exact for an affine one). The radial
/// projection q -> q / |q| has Jacobian (I - q q^T / |q|^2) / |q|, of norm 1 / |q|, so on the
/// (convex) cell it is (1 / min |q|)-Lipschitz; the cell's cube coordinates span 2 ds x 2 dt.
double imageDiameter(const Patch& p, const Cell& c) {
  const double ds = c.s1 - c.s0, dt = c.t1 - c.t0;
  if (!p.sphere) return std::hypot(ds * p.uLength(), dt * p.vLength());
  const double qu = smallestMagnitude(-1 + 2 * c.s0, -1 + 2 * c.s1);
  const double qv = smallestMagnitude(-1 + 2 * c.t0, -1 + 2 * c.t1);
  return 2 * (p.primitive->radius * std::hypot(ds, dt) / std::sqrt(1 + qu * qu + qv * qv));
}

CellImage cellImage(const Patch& p, const Cell& c, double margin) {
  const double diameter = imageDiameter(p, c);
  if (!p.sphere) {
    // Affine: the image is the rectangle of the corners' images, exactly.
    AABB<3> box;
    box.extend(p.point(c.s0, c.t0));
    box.extend(p.point(c.s1, c.t1));
    return {box.expanded(margin), diameter};
  }
  // Every image point is within half the diameter of the image of the cell's center.
  const Vec<3> middle = p.point(0.5 * (c.s0 + c.s1), 0.5 * (c.t0 + c.t1));
  const AABB<3> ball = AABB<3>{p.primitive->center, p.primitive->center}.expanded(p.primitive->radius);
  return {AABB<3>{middle, middle}.expanded(0.5 * diameter).intersection(ball).expanded(margin), diameter};
}

/// Area of the cell's image (exact: affine, or r^2 times the solid angle the cube-face rectangle
/// subtends at the center), for the estimate made before the work.
double cellArea(const Patch& p, const Cell& c) {
  if (!p.sphere) return (c.s1 - c.s0) * p.uLength() * (c.t1 - c.t0) * p.vLength();
  auto f = [](double a, double b) { return std::atan(a * b / std::sqrt(1 + a * a + b * b)); };
  const double a0 = -1 + 2 * c.s0, a1 = -1 + 2 * c.s1, b0 = -1 + 2 * c.t0, b1 = -1 + 2 * c.t1;
  const double r = p.primitive->radius;
  return r * r * (f(a1, b1) - f(a0, b1) - f(a1, b0) + f(a0, b0));
}

struct Candidate {
  Vec<3> x;
  double g = 0;
  std::uint32_t patch = 0;
  std::uint32_t priority = 0;  ///< hashed; ties go to the earlier generated
};

/// Candidates in generation order, held elsewhere.
struct CandidateSpan {
  const Candidate* data = nullptr;
  std::size_t size = 0;
  const Candidate* begin() const { return data; }
  const Candidate* end() const { return data + size; }
};

/// The candidates in generation order (spans) and the buffers that hold them.
struct GeneratedCandidates {
  std::vector<CandidateSpan> spans;
  std::vector<std::vector<Candidate>> buffers;
};

/// A cell whose subtree one task refines.
struct Task {
  std::uint32_t patch;
  Cell cell;
};

/// Refines patches and draws their candidates; each cell depends only on the patch, its path and
/// the seed, so the candidates do not depend on how the subtrees are shared among threads.
class PatchSampler {
 public:
  PatchSampler(const CsgDomain<3>& domain, const SpacingField<3>& field, double scale, double eps,
               const SurfaceSamplingOptions& options, double estimatedCells, std::atomic<std::uint64_t>& cellsSoFar)
      : domain_(domain), field_(field), scale_(scale), eps_(eps), estimatedCells_(estimatedCells), options_(options),
        cellsSoFar_(cellsSoFar) {}
  ~PatchSampler() { cellsSoFar_ += unflushed_; }

  /// Refine the cell's subtree; cells at depth `taskDepth` are handed to `tasks` instead when
  /// tasks is not null.
  void refine(const Patch& patch, const Cell& cell, std::vector<Candidate>& out, std::vector<Task>* tasks,
              int taskDepth) {
    if (tasks && cell.depth == taskDepth) {
      tasks->push_back({std::uint32_t(patch.index), cell});
      return;
    }
    // A cell with an inherited g needs only its image's diameter: its box is for the tests and
    // the bounds (measured: the refinement of the 10^6-seed cube's faces 53 -> 43 ms).
    bool clear = cell.clear;
    double g = cell.g, gLow = g, diameter;
    if (g == 0) {
      const CellImage image = cellImage(patch, cell, eps_);
      if (!clear) {
        // signedBound is 1-Lipschitz and 0 on the boundary: Inside / Outside boxes hold no boundary point.
        if (domain_.classify(image.box) != BoxClass::Boundary) return;
        if (clearOfOtherSurfaces(patch, image.box)) {
          // Whether a point is on the boundary is now the same over the cell: test it once.
          if (!onBoundary(patch, 0.5 * (cell.s0 + cell.s1), 0.5 * (cell.t0 + cell.t1))) return;
          clear = true;
        }
      }
      const Interval bounds = field_.bounds(image.box);
      gLow = scale_ * bounds.lo;
      if (clear && bounds.lo == bounds.hi) g = gLow;
      diameter = image.diameter;
    } else {
      diameter = imageDiameter(patch, cell);
    }
    const double target = clear ? gLow : gLow / options_.creaseRefinement;
    if (diameter > target) {
      if (cell.depth < options_.maxDepth) {
        // Bisect the longer side on the surface: thin faces get cells of aspect <= 2, not slivers.
        Cell a = cell;
        a.depth = cell.depth + 1;
        a.clear = clear;
        a.g = g;
        Cell b = a;
        a.hash = mix64(cell.hash ^ 1);
        b.hash = mix64(cell.hash ^ 2);
        if ((cell.s1 - cell.s0) * patch.uLength() >= (cell.t1 - cell.t0) * patch.vLength())
          a.s1 = b.s0 = 0.5 * (cell.s0 + cell.s1);
        else
          a.t1 = b.t0 = 0.5 * (cell.t0 + cell.t1);
        refine(patch, a, out, tasks, taskDepth);
        refine(patch, b, out, tasks, taskDepth);
        return;
      }
      ++unresolved_;
    }
    countCell();
    const double s = cell.s0 + unitInterval(mix64(cell.hash ^ 3)) * (cell.s1 - cell.s0);
    const double t = cell.t0 + unitInterval(mix64(cell.hash ^ 4)) * (cell.t1 - cell.t0);
    if (!clear && !onBoundary(patch, s, t)) return;
    const Vec<3> x = patch.point(s, t);
    out.push_back({x, g > 0 ? g : scale_ * field_.value(x), std::uint32_t(patch.index),
                   std::uint32_t(mix64(cell.hash ^ 0x9e37) >> 32)});
  }
  std::uint64_t cells() const { return cells_; }
  std::uint64_t unresolved() const { return unresolved_; }

  static LimitError refusal(const SurfaceSamplingOptions& options, double estimatedCells) {
    return LimitError("the surfaces need more than the limit of " + formatCount(double(options.maxCells)) +
                      " cells (estimated " + formatCount(estimatedCells) + "); coarsen the spacing or raise the limit");
  }

 private:
  static constexpr std::uint64_t kFlush = 1024;  ///< cells counted locally between updates of the shared count

  void countCell() {
    ++cells_;
    // The estimate can miss strong grading: refuse once the shared count passes the limit.
    if (++unflushed_ == kFlush) {
      unflushed_ = 0;
      if ((cellsSoFar_ += kFlush) > options_.maxCells) throw refusal(options_, estimatedCells_);
    }
  }

  /// Whether every other primitive's membership is the same at all points of the box; the own
  /// primitive's is too on either side of its surface, so whether a point of the patch in the
  /// box (offset by eps either way, which stays in the box) is on the boundary is then the same
  /// for all of them.
  bool clearOfOtherSurfaces(const Patch& patch, const AABB<3>& box) const {
    const Vec<3> c = box.center();
    const double r = box.halfDiagonal();
    for (const CsgNode<3>* q : domain_.primitives()) {
      if (q == patch.primitive) continue;
      if (!patch.sphere && q->op == CsgOp::Box) {
        if (!boxConstantOnFace(patch, *q, box)) return false;
      } else if (std::abs(primitiveSignedDistance(*q, c)) <= r) {
        return false;  // q's surface may cross the box
      }
    }
    return true;
  }
  /// For a box q and the box of a cell on a box face: the offset points (w -+ eps, u, v) of the
  /// cell are in q iff that plane meets q's slab and (u, v) lies in q's rectangle, so q's state
  /// (inside, on, outside) is the same for all of them when q misses both planes, or the cell's
  /// rectangle (grown by the margin) lies inside q's, or apart from it along an axis. Exact where
  /// faces coincide (a face shared inside a union), where the distance test never clears a cell.
  static bool boxConstantOnFace(const Patch& patch, const CsgNode<3>& q, const AABB<3>& box) {
    const int a = patch.axis, u = patch.uAxis, v = patch.vAxis;
    auto inSlab = [&](double y) { return y >= q.box.lo[a] && y <= q.box.hi[a]; };
    if (!inSlab(box.lo[a]) && !inSlab(box.hi[a])) return true;
    auto inside = [&](int i) { return box.lo[i] >= q.box.lo[i] && box.hi[i] <= q.box.hi[i]; };
    auto apart = [&](int i) { return box.hi[i] < q.box.lo[i] || box.lo[i] > q.box.hi[i]; };
    return (inside(u) && inside(v)) || apart(u) || apart(v);
  }
  /// On the boundary iff exactly one side of the surface is in the domain: this drops faces shared
  /// inside a union and keeps faces that coincide on the boundary.
  bool onBoundary(const Patch& patch, double s, double t) const {
    const Vec<3> x = patch.point(s, t);
    const Vec<3> n = eps_ * patch.normal(s, t);
    return domain_.contains(x - n) != domain_.contains(x + n);
  }

  const CsgDomain<3>& domain_;
  const SpacingField<3>& field_;
  double scale_, eps_, estimatedCells_;
  const SurfaceSamplingOptions& options_;
  std::atomic<std::uint64_t>& cellsSoFar_;
  std::uint64_t cells_ = 0, unresolved_ = 0, unflushed_ = 0;
};

/// The leaf count the patches need at least about, from a fixed coarse grid per patch: a leaf of
/// diameter <= g has area <= g^2 / 2 (a rectangle of diagonal d has area <= d^2 / 2; a sphere
/// cell's image area is at most its cube area / min|q|^3 times r^2, below the same bound), summed
/// over the coarse cells that may hold boundary points with the upper bound of g over them.
double estimateCells(const CsgDomain<3>& domain, const SpacingField<3>& field, double scale,
                     const std::vector<Patch>& patches, double eps) {
  constexpr int kCoarse = 16;
  double total = 0;
  for (const Patch& p : patches)
    for (int i = 0; i < kCoarse; ++i)
      for (int j = 0; j < kCoarse; ++j) {
        Cell c;
        c.s0 = double(i) / kCoarse, c.s1 = double(i + 1) / kCoarse;
        c.t0 = double(j) / kCoarse, c.t1 = double(j + 1) / kCoarse;
        const AABB<3> box = cellImage(p, c, eps).box;
        if (domain.classify(box) != BoxClass::Boundary) continue;
        const double gHigh = scale * field.bounds(box).hi;
        total += cellArea(p, c) / (0.5 * gHigh * gHigh);
      }
  return total;
}

/// Cells at this bisection depth are refined as separate tasks (up to 256 per patch).
constexpr int kTaskDepth = 8;

/// A filter tile: a cube of one level over the index's cube, holding a contiguous range of the
/// candidates (in tile order), and the seeds accepted in it.
struct Tile {
  std::uint64_t code = 0;
  std::size_t begin = 0, end = 0;
  std::vector<Vec<3>> points;
  std::vector<double> spacing;
  std::vector<std::uint32_t> patch;
};

constexpr int kMaxTileLevel = 19;
/// Tiles are coarsened until they hold this many candidates on average (or too few tiles remain):
/// enough that the halo of neighbour seeds is a small share of a tile's index, few enough that
/// the index stays in cache.
constexpr std::size_t kCandidatesPerTile = 1024;
constexpr std::size_t kMinTiles = 64;

/// The greedy maximal independent set of the candidates (the lists, in generation order) with
/// `lower` placed first, for the order (colour, tile, priority, generation). Tiles are cubes of side
/// >= the largest g: tiles of the same parity class (of 8 colours) are a side apart, so they cannot
/// conflict and each colour is filtered in parallel, each tile against the seeds of its finished
/// neighbours: the same for any thread count. The candidates' buffers are freed once copied.
void filterCandidates(GeneratedCandidates&& generated, const FixedSeeds<3>& lower, const AABB<3>& bounds,
                      const std::vector<Patch>& patches, const SurfaceSamplingOptions& options, tbb::task_arena& arena,
                      SurfaceSeeds& out) {
  const std::vector<CandidateSpan>& lists = generated.spans;
  // The tiles' cube must hold every point (codes clamp at its border).
  AABB<3> region = bounds;
  double gMax = 0;
  for (std::size_t i = 0; i < lower.points.size(); ++i) {
    region.extend(lower.points[i]);
    gMax = std::max(gMax, lower.spacing[i]);
  }
  std::size_t total = 0;
  for (const auto& list : lists) {
    total += list.size;
    for (const Candidate& c : list) {
      region.extend(c.x);
      gMax = std::max(gMax, c.g);
    }
  }
  const double rootSide = std::max(region.maxExtent(), 1e-300);
  auto side = [&](int level) { return rootSide / double(std::uint64_t{1} << level); };
  int fineLevel = 0;
  while (fineLevel < kMaxTileLevel && side(fineLevel + 1) >= gMax) ++fineLevel;
  auto codeAt = [&](const Vec<3>& x, int level) {
    const long last = (long(1) << level) - 1;
    ICoord<3> c;
    for (int i = 0; i < 3; ++i)
      c[i] = std::uint32_t(std::clamp(long(std::floor((x[i] - region.lo[i]) / side(level))), 0L, last));
    return mortonEncode<3>(c);
  };
  // Each list's runs of candidates in one fine cell, the lists in parallel: candidates come in
  // runs of one cell (a patch is refined depth first), so the runs are sorted and moved, not the
  // candidates' codes (measured: an array of codes, fresh memory, took a fifth of the surfaces'
  // filter at 10^6 seeds, and neither it nor a serial pass over it scaled).
  struct Run {
    std::uint64_t code = 0;   ///< fine cell
    std::size_t count = 0;    ///< candidates
    std::size_t target = 0;   ///< where they go in tile order
  };
  std::vector<std::vector<Run>> runs(lists.size());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, lists.size(), [&](std::size_t l) {
      for (const Candidate& c : lists[l]) {
        const std::uint64_t code = codeAt(c.x, fineLevel);
        if (runs[l].empty() || runs[l].back().code != code) runs[l].push_back({code, 0, 0});
        ++runs[l].back().count;
      }
    });
  });
  // The fine cells that hold candidates, with their counts, in Morton order.
  std::vector<std::pair<std::uint64_t, std::size_t>> occupied;
  for (const auto& list : runs)
    for (const Run& r : list) occupied.emplace_back(r.code, r.count);
  arena.execute([&] { tbb::parallel_sort(occupied.begin(), occupied.end()); });
  std::size_t distinct = 0;
  for (const auto& run : occupied) {
    if (distinct > 0 && occupied[distinct - 1].first == run.first) {
      occupied[distinct - 1].second += run.second;
    } else {
      occupied[distinct++] = run;
    }
  }
  occupied.resize(distinct);
  // A coarser tile is a run of finer ones in Morton order.
  auto tilesAt = [&](int level) {
    const int shift = 3 * (fineLevel - level);
    std::size_t n = 0;
    for (std::size_t i = 0; i < occupied.size(); ++i)
      n += i == 0 || (occupied[i].first >> shift) != (occupied[i - 1].first >> shift);
    return n;
  };
  int tileLevel = fineLevel;
  std::size_t tileCount = tilesAt(tileLevel);
  while (tileLevel > 0 && total < tileCount * kCandidatesPerTile) {
    const std::size_t coarser = tilesAt(tileLevel - 1);
    if (coarser < kMinTiles) break;
    --tileLevel;
    tileCount = coarser;
  }
  const int shift = 3 * (fineLevel - tileLevel);
  std::vector<Tile> tiles;
  tiles.reserve(tileCount);
  for (std::size_t i = 0, first = 0; i < occupied.size(); first += occupied[i++].second) {
    const std::uint64_t code = occupied[i].first >> shift;
    if (tiles.empty() || tiles.back().code != code) tiles.push_back({code, first, first, {}, {}, {}});
    tiles.back().end = first + occupied[i].second;
  }
  std::vector<std::pair<std::uint64_t, std::size_t>>().swap(occupied);
  auto findTile = [&](std::uint64_t code) -> long {
    auto it = std::lower_bound(tiles.begin(), tiles.end(), code, [](const Tile& t, std::uint64_t c) { return t.code < c; });
    return it != tiles.end() && it->code == code ? long(it - tiles.begin()) : -1;
  };
  // Into tile order, each tile's candidates in generation order: the runs' places in order
  // (serially), then the moves (the lists in parallel, which also fault the array's pages in).
  LargeArray<Candidate> candidates(total);
  {
    std::vector<std::size_t> next(tiles.size());
    for (std::size_t t = 0; t < tiles.size(); ++t) next[t] = tiles[t].begin;
    long t = -1;
    for (auto& list : runs)
      for (Run& r : list) {
        const std::uint64_t code = r.code >> shift;
        if (t < 0 || tiles[std::size_t(t)].code != code) t = findTile(code);  // neighbours mostly share a tile
        r.target = next[std::size_t(t)];
        next[std::size_t(t)] += r.count;
      }
  }
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, lists.size(), [&](std::size_t l) {
      std::size_t i = 0;
      for (const Run& r : runs[l]) {
        std::memcpy(candidates.data() + r.target, lists[l].data + i, r.count * sizeof(Candidate));
        i += r.count;
      }
    });
  });
  std::vector<std::vector<Run>>().swap(runs);
  generated = GeneratedCandidates{};
  std::vector<std::pair<std::uint64_t, std::uint32_t>> lowerByTile(lower.points.size());
  for (std::uint32_t i = 0; i < lower.points.size(); ++i) lowerByTile[i] = {codeAt(lower.points[i], tileLevel), i};
  std::sort(lowerByTile.begin(), lowerByTile.end());

  // The interior filter's strike-out (candidate_buckets.h), kept per worker from tile to tile:
  // each seed, of the halo and then each accepted one, strikes out the candidates it conflicts
  // with, and a candidate still live at its turn is accepted, the same test in the same order as
  // the seed grid's query by each candidate, which it replaces (the boundary pass, 7 interleaved
  // runs: 24.3 -> 23.0 ms on bench/run's graded scene, 31.0 -> 28.5 ms on the 10^6 cube; the
  // same seeds on every example scene; the seed grid was 4x faster than a hashed grid per level).
  tbb::enumerable_thread_specific<CandidateBuckets<3>> strikes;
  tbb::enumerable_thread_specific<std::vector<SpacedPoint<3>>> halos, tilePoints;
  tbb::enumerable_thread_specific<std::vector<std::uint64_t>> orders, sortScratch;
  tbb::enumerable_thread_specific<std::vector<std::uint32_t>> sortCounts;
  auto filterTile = [&](Tile& tile) {
    // The tile's candidates by priority, ties in generation order: unique keys (priority, place)
    // sorted, not the candidates (measured at 10^6 seeds, min of 7: the tiles' filter 21.8 -> 20.4 ms).
    std::vector<std::uint64_t>& order = orders.local();
    order.resize(tile.end - tile.begin);
    std::vector<SpacedPoint<3>>& points = tilePoints.local();
    points.resize(tile.end - tile.begin);
    AABB<3> box;
    double gTop = candidates[tile.begin].g;
    for (std::size_t k = tile.begin; k < tile.end; ++k) {
      const Candidate& c = candidates[k];
      order[k - tile.begin] = std::uint64_t(c.priority) << 32 | (k - tile.begin);
      points[k - tile.begin] = {c.x, c.g};
      box.extend(c.x);
      gTop = std::max(gTop, c.g);
    }
    sortDistinctKeys(order, sortScratch.local(), sortCounts.local());
    CandidateBuckets<3>& buckets = strikes.local();
    buckets.reset(points.data(), points.size(), gTop, false, 0);
    // The lower seeds and the neighbours' seeds that can conflict with a candidate: closer
    // than its g <= gTop to the candidates' box.
    std::vector<SpacedPoint<3>>& halo = halos.local();
    halo.clear();
    const AABB<3> reach = box.expanded(gTop);
    forEachAdjacentCell<3>(tileLevel, tile.code, [&](int step, std::uint64_t code) {
      for (auto it = std::lower_bound(lowerByTile.begin(), lowerByTile.end(), std::make_pair(code, 0u));
           it != lowerByTile.end() && it->first == code; ++it)
        if (reach.contains(lower.points[it->second])) halo.push_back({lower.points[it->second], lower.spacing[it->second]});
      const long nt = step == kSelfStep<3> ? -1 : findTile(code);
      if (nt < 0) return;
      const Tile& other = tiles[std::size_t(nt)];
      for (std::size_t k = 0; k < other.points.size(); ++k)
        if (reach.contains(other.points[k])) halo.push_back({other.points[k], other.spacing[k]});
    });
    for (const SpacedPoint<3>& h : halo) buckets.strikeOut(h, 0);
    for (const std::uint64_t key : order) {
      const std::uint32_t i = std::uint32_t(key & 0xffffffffu);
      if (buckets.strikesAt(buckets.slotOf(i)) != 0) continue;
      const Candidate& c = candidates[tile.begin + i];
      buckets.strikeOut(points[i], 0);
      tile.points.push_back(c.x);
      tile.spacing.push_back(c.g);
      tile.patch.push_back(c.patch);
    }
  };
  std::array<std::vector<std::size_t>, 8> byColour;
  for (std::size_t t = 0; t < tiles.size(); ++t) byColour[parityClass<3>(tiles[t].code)].push_back(t);
  for (const auto& list : byColour)
    arena.execute([&] {
      tbb::parallel_for(std::size_t{0}, list.size(), [&](std::size_t i) { filterTile(tiles[list[i]]); },
                        tbb::simple_partitioner());
    });

  if (options.keepCandidates)
    for (const Candidate& c : candidates) out.candidatePoints.push_back(c.x);
  // The tiles' seeds in tile order, copied in parallel into arrays sized once (growing them
  // copied and faulted in fresh pages again and again: 12 of the filter's 63 ms at 10^6 seeds).
  std::vector<std::size_t> at(tiles.size() + 1, 0);
  for (std::size_t t = 0; t < tiles.size(); ++t) at[t + 1] = at[t] + tiles[t].points.size();
  reservePopulated(out.seeds.points, at.back());
  out.seeds.points.resize(at.back());
  out.seeds.spacing.resize(at.back());
  out.surface.resize(at.back());
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, tiles.size(), [&](std::size_t t) {
      const Tile& tile = tiles[t];
      std::copy(tile.points.begin(), tile.points.end(), out.seeds.points.begin() + long(at[t]));
      std::copy(tile.spacing.begin(), tile.spacing.end(), out.seeds.spacing.begin() + long(at[t]));
      for (std::size_t k = 0; k < tile.patch.size(); ++k) out.surface[at[t] + k] = patches[tile.patch[k]].surface;
    });
  });
}

}  // namespace

SurfaceSeeds sampleSurfaces(const CsgDomain<3>& domain, const SpacingField<3>& field, double scale,
                            const FixedSeeds<3>& lower, const SurfaceSamplingOptions& options) {
  if (lower.points.size() != lower.spacing.size())
    throw std::invalid_argument("lower seeds: " + std::to_string(lower.points.size()) + " points but " +
                                std::to_string(lower.spacing.size()) + " spacing values");
  if (!(scale > 0) || !std::isfinite(scale))
    throw std::invalid_argument("surface sampling: expected a positive finite scale, got " + std::to_string(scale));
  if (!(options.relativeTolerance > 0) || !(options.relativeTolerance < 1e-3))
    throw std::invalid_argument("surface sampling: expected a relative tolerance in (0, 1e-3), got " +
                                std::to_string(options.relativeTolerance));
  if (!(options.creaseRefinement >= 1) || !std::isfinite(options.creaseRefinement))
    throw std::invalid_argument("surface sampling: expected a crease refinement >= 1, got " +
                                std::to_string(options.creaseRefinement));
  SurfaceSeeds out;
  const AABB<3>& bounds = domain.bounds();
  if (bounds.empty()) return out;
  const double eps = options.relativeTolerance * bounds.maxExtent();
  const std::vector<Patch> patches = makePatches(domain);
  out.patches = patches.size();

  out.estimatedCells = estimateCells(domain, field, scale, patches, eps);
  if (out.estimatedCells > double(options.maxCells))
    throw LimitError("the surfaces need about " + formatCount(out.estimatedCells) + " cells, more than the limit " +
                     formatCount(double(options.maxCells)) + "; coarsen the spacing or raise the limit");

  // 1. Refinement and candidates: the top of every patch here, its subtrees in parallel tasks.
  auto t0 = std::chrono::steady_clock::now();
  std::atomic<std::uint64_t> cellsSoFar{0};
  const std::uint64_t seedHash = mix64(options.seed ^ 0x5ca1ab1e);
  std::vector<Task> tasks;
  // The candidates in generation order: the cells refined here, then those of each task. The
  // tasks append to their worker's buffer, reserved once on huge pages for 4 times the estimate
  // (about half the cells on a cube; what is not touched costs no memory). Measured on the
  // 10^6-seed cube, min of 7 interleaved: a vector per task, 6100 page faults and 0.095 s for the
  // boundary pass; the buffers, 5300 and 0.079 s.
  std::vector<Candidate> topCandidates;
  {
    PatchSampler top(domain, field, scale, eps, options, out.estimatedCells, cellsSoFar);
    for (const Patch& patch : patches) {
      Cell root;
      root.hash = mix64(seedHash ^ mix64(patch.key));
      top.refine(patch, root, topCandidates, &tasks, kTaskDepth);
    }
    out.cells += top.cells();
    out.unresolvedCells += top.unresolved();
  }
  std::vector<std::uint64_t> cells(tasks.size()), unresolved(tasks.size());
  struct TaskCandidates {
    const std::vector<Candidate>* buffer = nullptr;  ///< the worker's that refined the task
    std::size_t first = 0, count = 0;
  };
  std::vector<TaskCandidates> taskCandidates(tasks.size());
  tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
  tbb::enumerable_thread_specific<std::vector<Candidate>> buffers;
  const std::size_t expectedPerWorker = std::size_t(out.estimatedCells / double(arena.max_concurrency()));
  const std::size_t perWorker = 4 * expectedPerWorker + 1024;
  arena.execute([&] {
    tbb::parallel_for(std::size_t{0}, tasks.size(), [&](std::size_t k) {
      std::vector<Candidate>& buffer = buffers.local();
      if (buffer.capacity() == 0) {
        reserveLarge(buffer, perWorker);
        populatePages(buffer.data(), expectedPerWorker * sizeof(Candidate));
      }
      const std::size_t start = buffer.size();
      PatchSampler sampler(domain, field, scale, eps, options, out.estimatedCells, cellsSoFar);
      sampler.refine(patches[tasks[k].patch], tasks[k].cell, buffer, nullptr, 0);
      taskCandidates[k] = {&buffer, start, buffer.size() - start};
      cells[k] = sampler.cells();
      unresolved[k] = sampler.unresolved();
    });
  });
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    out.cells += cells[k];
    out.unresolvedCells += unresolved[k];
  }
  if (out.cells > options.maxCells) throw PatchSampler::refusal(options, out.estimatedCells);
  // The buffers are final now: the spans can point into them.
  GeneratedCandidates generated;
  generated.spans.resize(1 + tasks.size());
  generated.spans[0] = {topCandidates.data(), topCandidates.size()};
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const TaskCandidates& c = taskCandidates[k];
    generated.spans[1 + k] = {c.buffer->data() + c.first, c.count};
  }
  for (const auto& span : generated.spans) out.candidates += span.size;
  generated.buffers.push_back(std::move(topCandidates));
  for (std::vector<Candidate>& buffer : buffers) generated.buffers.push_back(std::move(buffer));
  out.secondsRefine = secondsSince(t0);

  // 2. The filter.
  t0 = std::chrono::steady_clock::now();
  filterCandidates(std::move(generated), lower, bounds, patches, options, arena, out);
  out.secondsFilter = secondsSince(t0);
  return out;
}

}  // namespace wellspaced
