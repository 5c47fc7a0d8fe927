/// @file voxelize.h
/// @brief Voxelize a 3D CSG domain into an OpenVDB signed-distance level set (FloatGrid) whose
///        narrow band holds the true Euclidean distance, and expose it as a BoundaryDistance;
///        estimate the domain's local feature size on the same kind of lattice.
///
/// OpenVDB types stay inside voxelize.cpp: this header is light.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "wellspaced/csg/boundary_distance.h"
#include "wellspaced/csg/csg_tree.h"

namespace wellspaced {

/// Where the band's distances come from.
enum class VoxelizeMethod {
  /// Distances to a dual-contouring mesh of the CSG level set (tools::meshToVolume): Euclidean on
  /// both sides, for every expression.
  Mesh,
  /// signedBound of the CSG at the voxels, when it is exact inside (CsgDomain::exactInside) and
  /// the exterior band is thin: exact inside (curved parts too); outside a lower bound of the
  /// distance, exact at faces and at a primitive's own edges and corners, and near an edge that
  /// the operators make, of dihedral angle phi inside, at least sin(phi / 2) times the distance
  /// (0.71 at a right angle; where a sphere meets a face at a shallow angle it is small, and the
  /// active voxels there reach beyond the exterior band's width).
  Analytic
};

/// "mesh" or "analytic": the method's name in reports.
inline const char* voxelizeMethodName(VoxelizeMethod m) {
  return m == VoxelizeMethod::Analytic ? "analytic" : "mesh";
}

struct VoxelizeOptions {
  double voxelSize = 0.01;        ///< grid resolution (length units), > 0
  double bandWidth = 0.03;        ///< half-width of the narrow band (length units) inside the domain
  /// Outside the domain (length units): 0, the same as bandWidth, with Euclidean distances as
  /// inside. Else at most bandWidth and at least two voxels: the thin band that the trilinear
  /// stencils of points inside and on the boundary read. Its values are then never more than the
  /// distance but may be less (VoxelizeMethod::Analytic). Distances read outside beyond it are
  /// this width (Analytic: at most this width, near the sharp edges the operators make).
  double exteriorBandWidth = 0;
  std::uint64_t maxVoxels = 400'000'000;  ///< refuse (LimitError) if the estimate exceeds this
};

struct VoxelizeStats {
  double voxelSize = 0;           ///< resolution actually used
  double bandWidth = 0;           ///< band half-width actually used inside (length units)
  double exteriorBandWidth = 0;   ///< ... and outside
  int bandVoxels = 0;             ///< band half-width in voxels
  VoxelizeMethod method = VoxelizeMethod::Mesh;  ///< how the distances were computed
  std::uint64_t estimatedVoxels = 0;  ///< estimate made before the work
  std::uint64_t activeVoxels = 0; ///< active voxels of the final grid
  std::uint64_t memoryBytes = 0;  ///< grid memory
};

/// Estimated number of active voxels of the narrow band (an upper bound: boundary measure of the
/// primitives times the band's thickness inside and outside, capped by the voxel count of the
/// bounding box expanded by the exterior band). exteriorBandWidth as VoxelizeOptions' (0: bandWidth).
std::uint64_t estimateBandVoxels(const CsgDomain<3>& domain, double voxelSize, double bandWidth,
                                 double exteriorBandWidth = 0);

/// @brief Build the signed-distance grid of the domain.
/// With a thin exterior band and an expression whose signedBound is exact inside, the band is
/// signedBound at the voxels (VoxelizeMethod::Analytic). Otherwise primitives are rasterized as
/// level sets, combined with OpenVDB's CSG operations, and the result is rebuilt so that the
/// whole band holds true Euclidean distances to the zero crossing (VoxelizeMethod::Mesh).
/// @param domain the CSG domain
/// @param options resolution and band; see VoxelizeOptions
/// @param[out] stats optional statistics
/// @param alongside work of the caller's that needs no grid (empty: none), run on the calling
///        thread once the options are checked: while OpenVDB's module loads, when it loads now
///        (the first call that needs it binds its symbols on one core, about 40 ms here); TBB may
///        be used in it
/// @throw LimitError if the estimated voxel count exceeds options.maxVoxels
/// @throw std::invalid_argument if voxelSize or bandWidth is not positive
/// @throw whatever alongside throws (after the load ends)
std::shared_ptr<const BoundaryDistance<3>> voxelizeDomain(const CsgDomain<3>& domain,
                                                         const VoxelizeOptions& options,
                                                         VoxelizeStats* stats = nullptr,
                                                         const std::function<void()>& alongside = {});

/// Signed distance read from the grid (negative inside), trilinearly interpolated; for tests.
double sampleSignedDistance(const BoundaryDistance<3>& grid, const Vec<3>& x);

// ---------------------------------------------------------------------------------------------
// The local feature size.

/// @brief The domain's local feature size lfs(x) = dist(x, boundary) + dist(x, M), M the medial
/// axis of the domain's interior, estimated at the points of the voxel lattice (see
/// estimateFeatureSize). Lattice point i is the world point i * voxelSize, as in the distance
/// grid. Points are stored in blocks of 8^3 over a box of blocks that covers the domain's box;
/// a block that is not stored lies entirely at least `reach` from the boundary.
struct FeatureSizeLattice {
  static constexpr int kBlockSide = 8;
  static constexpr int kBlockPoints = kBlockSide * kBlockSide * kBlockSide;
  /// Values of one block, the first coordinate fastest.
  using Block = std::array<float, kBlockPoints>;

  double voxelSize = 0;              ///< lattice spacing (length units)
  double reach = 0;                  ///< estimates are clamped to it; unstored points read it
  std::array<int, 3> firstBlock{};   ///< block coordinates of the box's lowest block
  std::array<int, 3> blockCounts{};  ///< blocks of the box along each axis
  /// Per block of the box (first coordinate fastest): its index in `blocks`, or -1.
  std::vector<std::int32_t> blockIndex;
  /// The estimate (<= reach) at points inside the domain; +infinity at points outside it.
  std::vector<Block> blocks;

  /// Index of the stored block holding lattice point i (-1: none), and the point's offset in it.
  std::int32_t locate(const std::array<int, 3>& i, int& offset) const {
    int b[3], o[3];
    for (int k = 0; k < 3; ++k) {
      const long local = long(i[k]) - long(firstBlock[k]) * kBlockSide;
      if (local < 0 || local >= long(blockCounts[k]) * kBlockSide) return -1;
      b[k] = int(local / kBlockSide);
      o[k] = int(local % kBlockSide);
    }
    offset = (o[2] * kBlockSide + o[1]) * kBlockSide + o[0];
    return blockIndex[(std::size_t(b[2]) * std::size_t(blockCounts[1]) + std::size_t(b[1])) *
                          std::size_t(blockCounts[0]) + std::size_t(b[0])];
  }
  /// The value at lattice point i: reach where no block is stored.
  float at(const std::array<int, 3>& i) const {
    int offset = 0;
    const std::int32_t b = locate(i, offset);
    return b < 0 ? float(reach) : blocks[std::size_t(b)][std::size_t(offset)];
  }

  /// The 3^3 blocks around one block (-1: not stored), for a point's neighbours in sweeps.
  struct Neighbours {
    std::array<std::int32_t, 27> around;
    int x = 0, y = 0, z = 0;  ///< the point's offset in its block along each axis
    /// Whether all 26 neighbours are in the point's own block (offset + dx + 8 dy + 64 dz).
    bool inner() const {
      return x > 0 && y > 0 && z > 0 && x < kBlockSide - 1 && y < kBlockSide - 1 && z < kBlockSide - 1;
    }
    /// The block and offset of the point at (dx, dy, dz) in {-1, 0, 1}^3 from it.
    std::int32_t operator()(int dx, int dy, int dz, int& offset) const {
      static_assert(kBlockSide == 8, "offsets wrap with & 7");
      const int lx = x + dx, ly = y + dy, lz = z + dz;
      const int sx = lx < 0 ? 0 : lx < kBlockSide ? 1 : 2, sy = ly < 0 ? 0 : ly < kBlockSide ? 1 : 2;
      const int sz = lz < 0 ? 0 : lz < kBlockSide ? 1 : 2;
      offset = ((lz & 7) * kBlockSide + (ly & 7)) * kBlockSide + (lx & 7);
      return around[std::size_t(sx + 3 * sy + 9 * sz)];
    }
  };

  /// Visit the points of the stored blocks in raster order (z, then y, then x; all ascending when
  /// forward, all descending otherwise) as visit(block, offset, point, neighbours), point the
  /// lattice coordinates: the order of the sweeps of distance transforms.
  template <class Visit>
  void sweep(bool forward, Visit&& visit) const {
    const int nx = blockCounts[0], ny = blockCounts[1], nz = blockCounts[2];
    auto blockAt = [&](int bx, int by, int bz) -> std::int32_t {
      if (bx < 0 || by < 0 || bz < 0 || bx >= nx || by >= ny || bz >= nz) return -1;
      return blockIndex[(std::size_t(bz) * std::size_t(ny) + std::size_t(by)) * std::size_t(nx) + std::size_t(bx)];
    };
    Neighbours n;
    for (int iz = 0; iz < nz * kBlockSide; ++iz) {
      const int z = forward ? iz : nz * kBlockSide - 1 - iz, bz = z / kBlockSide;
      n.z = z % kBlockSide;
      for (int iy = 0; iy < ny * kBlockSide; ++iy) {
        const int y = forward ? iy : ny * kBlockSide - 1 - iy, by = y / kBlockSide;
        n.y = y % kBlockSide;
        for (int ibx = 0; ibx < nx; ++ibx) {
          const int bx = forward ? ibx : nx - 1 - ibx;
          const std::int32_t b = blockAt(bx, by, bz);
          if (b < 0) continue;
          for (int k = 0; k < 27; ++k) n.around[std::size_t(k)] = blockAt(bx + k % 3 - 1, by + k / 3 % 3 - 1, bz + k / 9 - 1);
          for (int ix = 0; ix < kBlockSide; ++ix) {
            n.x = forward ? ix : kBlockSide - 1 - ix;
            const std::array<int, 3> point{(firstBlock[0] + bx) * kBlockSide + n.x, (firstBlock[1] + by) * kBlockSide + n.y,
                                           (firstBlock[2] + bz) * kBlockSide + n.z};
            visit(b, (n.z * kBlockSide + n.y) * kBlockSide + n.x, point, n);
          }
        }
      }
    }
  }
};

struct FeatureSizeOptions {
  double voxelSize = 0.01;  ///< lattice spacing (length units), > 0
  /// Clamp of the estimate and depth of the band inside the domain that gets one (length units),
  /// > 0: an estimate of at least reach reads reach.
  double reach = 0.1;
  std::uint64_t maxVoxels = 400'000'000;  ///< refuse (LimitError) if the estimate exceeds this
};

struct FeatureSizeStats {
  double voxelSize = 0;                ///< resolution actually used (length units)
  double reach = 0;                    ///< clamp actually used (length units)
  std::uint64_t estimatedVoxels = 0;   ///< lattice points estimated before the work
  std::uint64_t storedPoints = 0;      ///< lattice points of the stored blocks
  std::uint64_t interiorPoints = 0;    ///< of them inside the domain and within reach
  std::uint64_t medialPoints = 0;      ///< points of the medial axis found
  /// Twice the smallest local maximum (over the 26 neighbours) of the distance to the boundary
  /// at the points inside: the thickness of the thinnest wall, or the width of the thinnest rod
  /// or ball, within reach (length units); infinity if none.
  double thinnestPart = std::numeric_limits<double>::infinity();
  std::uint64_t memoryBytes = 0;       ///< the lattice's memory
};

/// @brief Estimate the domain's local feature size lfs(x) = d(x) + dist(x, M) at the lattice
/// points inside the domain, d the distance to the boundary and M its medial axis.
///
/// The boundary is the dual-contoured mesh of the CSG's sign on the lattice (as in
/// voxelizeDomain); OpenVDB's meshToVolume gives, in a band of depth reach inside the domain,
/// each point's closest polygon, hence its closest boundary point c(v) and d(v) = |v - c(v)|.
/// M is where the closest-point map jumps: for lattice neighbours v, u whose directions v - c(v)
/// and u - c(u) are more than 60 degrees apart and whose closest points are more than 1.5 voxels
/// apart (which a flat or concave piece of boundary never gives), the point of the edge [v, u]
/// equidistant from c(v) and c(u) is a medial point. dist(x, M) is the distance to the nearest
/// of them (vector propagation over the lattice). Then lfs = min(d + dist(x, M), reach).
///
/// Accuracy: d is the exact distance to a mesh within a small fraction of a voxel of the
/// boundary; medial points lie on their sheets to about a voxel, so the estimate is within about
/// a voxel of the true value (slab of thickness t: t/2; ball of radius R: R) where the sheets
/// are found. Not found are sheets whose two closest boundary directions differ by less than 60
/// degrees (convex creases flatter than 120 degrees, the thin ends of sheets near centers of
/// curvature): there the estimate follows the next sheet found and can exceed lfs; and walls
/// thinner than about two voxels, which the lattice does not resolve. At convex creases M reaches
/// the boundary, so lfs tends to 0 there (as the medial-axis feature size does).
///
/// Stored blocks: those within reach of the boundary by the CSG's conservative signed distance,
/// inside the domain's box widened by 3 voxels. Deterministic for any thread count.
/// @throw LimitError if the lattice would exceed options.maxVoxels points
/// @throw std::invalid_argument if voxelSize or reach is not positive and finite, or if no
///        lattice point lies inside the domain (the voxels are too coarse for it)
std::shared_ptr<const FeatureSizeLattice> estimateFeatureSize(const CsgDomain<3>& domain,
                                                              const FeatureSizeOptions& options,
                                                              FeatureSizeStats* stats = nullptr);

/// @brief The default voxel size of the feature-size lattice: fine enough for the thinnest part
/// the formula can tell from its size, no finer than that part and the band need.
///
/// A first pass, with at most 2.5 10^5 lattice points in the domain's box and 100 voxels along
/// its longest side (voxel min(extent / 100, cbrt(volume / 2.5 10^5))), measures the thinnest part
/// T (FeatureSizeStats::thinnestPart). The result is min(T / 4, max(floor / 2.5,
/// min(T, 2 reach) / 10)): 10 voxels across the thinnest part (or across twice the band, when
/// nothing thinner was found), so that the estimate's error, below half a voxel in the tests,
/// stays under 10% of its lfs there; no finer than floor / 2.5, as for the `boundary` term's
/// size, since below lfs = floor the terms are at their size; and at least 4 voxels across T
/// whatever floor says, so that the thinnest part stays resolved. Parts thinner than about two
/// voxels of the first pass can be missed: set grid.voxel_size for them.
/// @param floor the formula's featureSizeFloor() (length units), > 0
/// @param reach the band the formula needs (length units), >= 0; the first pass reaches 2 of its
///        voxels further
/// @throw std::invalid_argument unless floor > 0 and reach >= 0 are finite; as
///        estimateFeatureSize for the first pass
double defaultFeatureSizeVoxelSize(const CsgDomain<3>& domain, double floor, double reach,
                                   std::uint64_t maxVoxels);

}  // namespace wellspaced
