// Tests of the OpenVDB distance grid (voxelize.h) against analytic and brute-force distances, and
// of the local feature size estimate against closed forms and a brute-force medial axis.
#include <gtest/gtest.h>

#include "csg_builders.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <random>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <vector>

#include "wellspaced/csg/openvdb_module.h"
#include "wellspaced/csg/voxelize.h"
#include "wellspaced/errors.h"

namespace wellspaced {
namespace {

using V3 = Vec<3>;

V3 v3(double x, double y, double z) { return V3{{x, y, z}}; }

CsgNode<3> box(const V3& lo, const V3& hi) { return test::makeBox<3>(lo, hi); }
CsgNode<3> sphere(const V3& c, double r) { return test::makeSphere<3>(c, r); }
CsgNode<3> op(CsgOp o, std::vector<CsgNode<3>> children) { return test::makeOp<3>(o, std::move(children)); }

// ---------------------------------------------------------------------------------------------
// Reference distances

/// Exact signed distance to a sphere.
double sphereDistance(const V3& c, double r, const V3& x) { return distance(x, c) - r; }

/// Exact signed distance to a box (outside: to the nearest point; inside: to the nearest face).
double boxDistance(const V3& lo, const V3& hi, const V3& x) {
  bool inside = true;
  double s = 0, m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const double q = std::clamp(x[i], lo[i], hi[i]);
    s += (x[i] - q) * (x[i] - q);
    inside = inside && x[i] >= lo[i] && x[i] <= hi[i];
    m = std::min({m, x[i] - lo[i], hi[i] - x[i]});
  }
  return inside ? -m : std::sqrt(s);
}

bool member(const CsgNode<3>& n, const V3& x, bool closed) { return test::member<3>(n, x, closed); }

void collect(const CsgNode<3>& n, std::vector<const CsgNode<3>*>& out) {
  if (n.op == CsgOp::Box || n.op == CsgOp::Sphere) {
    out.push_back(&n);
    return;
  }
  for (const auto& c : n.children) collect(c, out);
}

/// Brute-force distance to the boundary of a CSG: the primitives' surfaces are sampled with a
/// spacing of about h, samples where membership changes across the surface are boundary points,
/// and distances are taken to the nearest of them (hashed in cells of size `range`). The result
/// overestimates the true distance by at most about h/sqrt(2) (and never underestimates it but
/// by the 1e-7 of the membership probe).
class BruteForceBoundary {
 public:
  BruteForceBoundary(const CsgNode<3>& root, double h, double range) : root_(root), cell_(range) {
    std::vector<const CsgNode<3>*> prims;
    collect(root, prims);
    for (const auto* p : prims) samplePrimitive(*p, h);
  }

  size_t size() const { return count_; }

  /// Signed distance (negative inside) when |d| < range, else +-range.
  double signedDistance(const V3& x) const {
    const Key k = key(x);
    double best = cell_ * cell_;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(pack({k[0] + dx, k[1] + dy, k[2] + dz}));
          if (it == cells_.end()) continue;
          for (const auto& p : it->second) best = std::min(best, squaredNorm(p - x));
        }
    const double d = std::sqrt(best);
    return member(root_, x, true) ? -d : d;
  }

 private:
  using Key = std::array<long, 3>;
  Key key(const V3& x) const {
    return {long(std::floor(x[0] / cell_)), long(std::floor(x[1] / cell_)),
            long(std::floor(x[2] / cell_))};
  }
  static long pack(const Key& k) { return (k[0] + 100000) * 40000000000L + (k[1] + 100000) * 200000L + (k[2] + 100000); }

  void add(const V3& x, const V3& n) {
    const double eps = 1e-7;
    if (member(root_, x + eps * n, true) == member(root_, x - eps * n, true)) return;
    cells_[pack(key(x))].push_back(x);
    ++count_;
  }

  void samplePrimitive(const CsgNode<3>& p, double h) {
    if (p.op == CsgOp::Sphere) {
      const int n = std::max(64, int(std::ceil(4 * M_PI * p.radius * p.radius / (h * h))));
      const double golden = M_PI * (3 - std::sqrt(5.0));
      for (int i = 0; i < n; ++i) {
        const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), t = golden * i;
        const V3 u = v3(r * std::cos(t), r * std::sin(t), z);
        add(p.center + p.radius * u, u);
      }
      return;
    }
    const V3 e = p.box.extent();
    for (int axis = 0; axis < 3; ++axis) {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      const int na = int(std::ceil(e[a] / h)) + 1, nb = int(std::ceil(e[b] / h)) + 1;
      for (int side = 0; side < 2; ++side)
        for (int i = 0; i < na; ++i)
          for (int j = 0; j < nb; ++j) {
            V3 x, n = V3::filled(0);
            x[axis] = side ? p.box.hi[axis] : p.box.lo[axis];
            x[a] = p.box.lo[a] + e[a] * i / (na - 1);
            x[b] = p.box.lo[b] + e[b] * j / (nb - 1);
            n[axis] = side ? 1 : -1;
            add(x, n);
          }
    }
  }

  const CsgNode<3>& root_;
  double cell_;
  std::unordered_map<long, std::vector<V3>> cells_;
  size_t count_ = 0;
};

// ---------------------------------------------------------------------------------------------
// The check shared by all shapes

struct CheckResult {
  int inBand = 0, beyond = 0;
  double maxError = 0;  // in voxels, over in-band points
  V3 worst;             // where
  std::shared_ptr<const BoundaryDistance<3>> grid;  // the grid checked, and its statistics
  VoxelizeStats stats;
};

/// Voxelization options: `band` inside and `exteriorBand` outside (0: the same), at `voxel`.
VoxelizeOptions bandOptions(double voxel, double band, double exteriorBand = 0) {
  VoxelizeOptions o;
  o.voxelSize = voxel;
  o.bandWidth = band;
  o.exteriorBandWidth = exteriorBand;
  return o;
}

/// What a grid holds outside the domain.
enum class Outside {
  Distance,   ///< the distance, within a voxel, in the exterior band; its width beyond
  LowerBound  ///< never more than the distance (VoxelizeMethod::Analytic with a sharp edge)
};

/// Voxelizes and compares at random points around the domain with `exact` (signed, negative
/// inside; exact where |d| < bandWidth at least inside, and outside where d < exteriorBand, or
/// bandWidth if exteriorBand is 0). Outside, a thin band may be wider (enclosed cavities get the
/// interior one): there the clamped distance lies between the two clampings.
CheckResult checkGrid(const CsgNode<3>& root, const std::function<double(const V3&)>& exact,
                      double voxel, double band, int samples, unsigned seed, double exteriorBand = 0,
                      Outside outside = Outside::Distance) {
  const CsgDomain<3> dom(root);
  CheckResult r;
  r.grid = voxelizeDomain(dom, bandOptions(voxel, band, exteriorBand), &r.stats);
  const BoundaryDistance<3>* grid = r.grid.get();
  const VoxelizeStats& st = r.stats;
  const double reach = grid->reach();
  EXPECT_EQ(st.bandVoxels, int(std::ceil(band / voxel)) + 1);
  EXPECT_NEAR(reach, st.bandVoxels * voxel, 1e-6 * reach);
  EXPECT_EQ(st.bandWidth, reach);
  const double outerBand = exteriorBand > 0 ? exteriorBand : band;
  const double outerReach = exteriorBand > 0 ? (std::ceil(exteriorBand / voxel) + 1) * voxel : reach;
  EXPECT_NEAR(st.exteriorBandWidth, outerReach, 1e-6 * reach);
  EXPECT_GT(st.activeVoxels, 0u);
  EXPECT_GT(st.memoryBytes, 0u);
  EXPECT_EQ(st.estimatedVoxels, estimateBandVoxels(dom, voxel, band, exteriorBand));

  std::mt19937_64 rng(seed);
  const AABB<3> region = dom.bounds().expanded(reach + 4 * voxel);
  std::uniform_real_distribution<double> u(0, 1);
  const double tol = voxel;
  for (int i = 0; i < samples; ++i) {
    V3 x;
    for (int k = 0; k < 3; ++k) x[k] = region.lo[k] + (region.hi[k] - region.lo[k]) * u(rng);
    const double d = exact(x);
    const double s = sampleSignedDistance(*grid, x);
    const double g = grid->distance(x);
    const double sideBand = d < 0 ? band : outerBand, sideReach = d < 0 ? reach : outerReach;
    // Everywhere: the clamped distance is within a voxel of the clamped truth (or below it).
    if (d < 0 || outside == Outside::Distance) {
      EXPECT_GE(g, std::min(std::abs(d), sideReach) - tol) << "x=" << x[0] << "," << x[1] << "," << x[2];
    }
    EXPECT_LE(g, std::min(std::abs(d), reach) + tol) << "x=" << x[0] << "," << x[1] << "," << x[2];
    EXPECT_LE(g, reach);
    if (d > 0 && outside == Outside::LowerBound) continue;  // the upper bound above is all
    if (std::abs(d) < sideBand) {
      ++r.inBand;
      EXPECT_NEAR(s, d, tol) << "x=" << x[0] << "," << x[1] << "," << x[2] << " exact " << d;
      if (std::abs(s - d) / voxel > r.maxError) {
        r.maxError = std::abs(s - d) / voxel;
        r.worst = x;
      }
    } else if (std::abs(d) >= sideReach + 2 * voxel) {
      ++r.beyond;
      if (d < 0 || exteriorBand == 0)
        EXPECT_FLOAT_EQ(g, sideReach) << "x=" << x[0] << "," << x[1] << "," << x[2] << " exact " << d;
      else
        EXPECT_GE(float(g), float(sideReach)) << "x=" << x[0] << "," << x[1] << "," << x[2] << " exact " << d;
      EXPECT_EQ(s < 0, d < 0);
    }
  }
  // Far away (outside the tree altogether) reads as the exterior band, outside.
  EXPECT_FLOAT_EQ(grid->distance(v3(1e3, -1e3, 5e2)), outerReach);
  EXPECT_GT(sampleSignedDistance(*grid, v3(1e3, -1e3, 5e2)), 0);
  EXPECT_EQ(grid->distance(v3(1e12, 0, 0)), reach);
  EXPECT_EQ(grid->distance(v3(std::nan(""), 0, 0)), reach);
  EXPECT_GT(r.inBand, samples / 20);
  return r;
}

/// Random points concentrated near the boundary are what the band test needs: use many samples.
constexpr int kSamples = 6000;

TEST(Voxelize, Sphere) {
  const V3 c = v3(0.1, -0.2, 0.3);
  const double rad = 0.5;
  for (double voxel : {0.02, 0.05}) {
    const auto r = checkGrid(sphere(c, rad), [&](const V3& x) { return sphereDistance(c, rad, x); },
                             voxel, 0.1, kSamples, 1);
    EXPECT_GT(r.beyond, 0);
    std::printf("sphere voxel %g: %d in band, max error %.3f voxel\n", voxel, r.inBand, r.maxError);
  }
}

TEST(Voxelize, Box) {
  const V3 lo = v3(-0.5, -0.3, 0.0), hi = v3(0.5, 0.6, 0.8);
  for (double voxel : {0.02, 0.04}) {
    const auto r = checkGrid(box(lo, hi), [&](const V3& x) { return boxDistance(lo, hi, x); }, voxel,
                             0.08, kSamples, 2);
    EXPECT_GT(r.beyond, 0);
    std::printf("box voxel %g: %d in band, max error %.3f voxel at (%.3f %.3f %.3f)\n", voxel,
                r.inBand, r.maxError, r.worst[0], r.worst[1], r.worst[2]);
  }
}

TEST(Voxelize, BoxMinusSphere) {
  // A spherical dent through the top face: creases along a circle, concave inside.
  const CsgNode<3> root = op(CsgOp::Difference, {box(v3(0, 0, 0), v3(1, 1, 1)),
                                                 sphere(v3(0.5, 0.5, 1.0), 0.35)});
  const double voxel = 0.025, band = 0.06;
  const BruteForceBoundary truth(root, voxel / 5, band + 10 * voxel);
  const auto r = checkGrid(root, [&](const V3& x) { return truth.signedDistance(x); }, voxel, band,
                           kSamples, 3);
  std::printf("box - sphere voxel %g: %d in band, max error %.3f voxel (%zu boundary samples)\n",
              voxel, r.inBand, r.maxError, truth.size());

  // The thin exterior band, from signedBound (Analytic): within a voxel at random points, and at
  // the voxels outside never above the distance (the sampled one is above the true distance),
  // nor below sin(phi / 2) of it at the crease circle (its dihedral angle phi is a right angle:
  // the sphere's center is on the face), up to the sampling's error.
  const auto thin = checkGrid(root, [&](const V3& x) { return truth.signedDistance(x); }, voxel, band,
                              kSamples, 4, voxel);
  const BoundaryDistance<3>& grid = *thin.grid;
  EXPECT_EQ(thin.stats.method, VoxelizeMethod::Analytic);
  const double floor = std::sin(0.25 * M_PI) - 0.02;
  int outside = 0;
  double lowest = 1;
  for (int i = -3; i <= 43; ++i)
    for (int j = -3; j <= 43; ++j)
      for (int k = 30; k <= 43; ++k) {
        const V3 x = voxel * v3(i, j, k);
        const double d = truth.signedDistance(x), g = sampleSignedDistance(grid, x);
        // Values within a float's rounding of the exterior band's width read clamped samples.
        if (d < 0.5 * voxel || g >= thin.stats.exteriorBandWidth * (1 - 1e-6)) continue;
        ++outside;
        EXPECT_LE(g, d + 1e-6) << x[0] << "," << x[1] << "," << x[2];
        lowest = std::min(lowest, g / d);
      }
  EXPECT_GT(outside, 1000);
  EXPECT_GE(lowest, floor);
  std::printf("thin band: max error %.3f voxel; outside, grid / distance >= %.3f\n", thin.maxError, lowest);
}

TEST(Voxelize, BoxWithEnclosedCavity) {
  // The boundary is two disjoint surfaces: the distance is the smaller of the two, closed form.
  // (levelSetRebuild's signed mesh conversion would fill the cavity in.)
  const V3 lo = v3(-0.5, -0.5, -0.5), hi = v3(0.5, 0.5, 0.5), c = v3(0.05, -0.03, 0.02);
  const double rad = 0.3;
  const CsgNode<3> root = op(CsgOp::Difference, {box(lo, hi), sphere(c, rad)});
  const auto r = checkGrid(
      root,
      [&](const V3& x) {
        const double d = std::min(std::abs(boxDistance(lo, hi, x)), std::abs(sphereDistance(c, rad, x)));
        return member(root, x, true) ? -d : d;
      },
      0.025, 0.06, kSamples, 10);
  std::printf("box with cavity voxel 0.025: %d in band, max error %.3f voxel\n", r.inBand,
              r.maxError);
}

/// Largest |grid - exact| (in voxels) at the voxel centers (no interpolation) within `radius`
/// voxels of the point c, where the exact distance is within the band.
double latticeError(const BoundaryDistance<3>& grid, const V3& c, double voxel, int radius,
                    const std::function<double(const V3&)>& exact) {
  double worst = 0;
  for (int i = -radius; i <= radius; ++i)
    for (int j = -radius; j <= radius; ++j)
      for (int k = -radius; k <= radius; ++k) {
        const V3 x = v3((std::round(c[0] / voxel) + i) * voxel, (std::round(c[1] / voxel) + j) * voxel,
                        (std::round(c[2] / voxel) + k) * voxel);
        const double d = exact(x);
        if (std::abs(d) >= grid.reach() - voxel) continue;
        worst = std::max(worst, std::abs(sampleSignedDistance(grid, x) - d) / voxel);
      }
  return worst;
}

TEST(Voxelize, ThinExteriorBandKeepsTheInsideExact) {
  // A box minus an enclosed sphere, whose signedBound is exact inside: with a thin exterior band
  // the grid is signedBound at the voxels (Analytic); with the symmetric band, distances to the
  // mesh. Deep inside, two voxels outside (the cavity is outside: its side gets the thin band or
  // more); fewer voxels; the same inside up to the mesh's chords of the sphere.
  const V3 lo = v3(-0.5, -0.5, -0.5), hi = v3(0.5, 0.5, 0.5), c = v3(0.05, -0.03, 0.02);
  const double rad = 0.3, voxel = 0.025, band = 0.1;
  const CsgNode<3> root = op(CsgOp::Difference, {box(lo, hi), sphere(c, rad)});
  auto exact = [&](const V3& x) {
    const double d = std::min(std::abs(boxDistance(lo, hi, x)), std::abs(sphereDistance(c, rad, x)));
    return member(root, x, true) ? -d : d;
  };
  const auto r = checkGrid(root, exact, voxel, band, kSamples, 14, voxel);
  EXPECT_GT(r.beyond, 0);
  const CsgDomain<3> dom(root);
  ASSERT_TRUE(dom.exactInside());
  VoxelizeStats ss;
  const auto a = voxelizeDomain(dom, bandOptions(voxel, band), &ss);
  const auto& b = r.grid;
  const VoxelizeStats& ts = r.stats;
  EXPECT_EQ(ss.method, VoxelizeMethod::Mesh);
  EXPECT_EQ(ts.method, VoxelizeMethod::Analytic);
  EXPECT_LT(double(ts.activeVoxels), 0.8 * double(ss.activeVoxels));
  // At every voxel inside within the band: exact (to float rounding); the mesh's distances are
  // not as close (its chords of the sphere, and the closest polygons its expansion misses).
  double analytic = 0, mesh = 0;
  const int n = int(std::round((hi[0] - lo[0]) / voxel));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      for (int k = 0; k <= n; ++k) {
        const V3 x = lo + voxel * v3(i, j, k);
        const double d = exact(x);
        if (d > 0 || d < -(band - voxel)) continue;
        analytic = std::max(analytic, std::abs(sampleSignedDistance(*b, x) - d) / voxel);
        mesh = std::max(mesh, std::abs(sampleSignedDistance(*a, x) - d) / voxel);
      }
  EXPECT_LT(analytic, 1e-5);
  EXPECT_LT(mesh, 0.5);
  std::printf("thin exterior band: %llu active voxels instead of %llu; lattice error %.2g voxel (mesh %.3f)\n",
              (unsigned long long)ts.activeVoxels, (unsigned long long)ss.activeVoxels, analytic, mesh);
}

TEST(Voxelize, ThinExteriorBandOfAUnionKeepsTheMesh) {
  // A union's signedBound is not the distance inside (concave creases): the thin band still
  // comes from the mesh, with the symmetric band's interior values (up to which of two equally
  // close polygons the band's expansion met first).
  const CsgNode<3> root = op(CsgOp::Union, {box(v3(0, 0, 0), v3(0.6, 0.4, 0.5)), sphere(v3(0.6, 0.4, 0.25), 0.22)});
  const CsgDomain<3> dom(root);
  ASSERT_FALSE(dom.exactInside());
  const double voxel = 0.025;
  VoxelizeStats ss, ts;
  const auto a = voxelizeDomain(dom, bandOptions(voxel, 0.1), &ss);
  const auto b = voxelizeDomain(dom, bandOptions(voxel, 0.1, voxel), &ts);
  EXPECT_EQ(ts.method, VoxelizeMethod::Mesh);
  EXPECT_LT(double(ts.activeVoxels), 0.8 * double(ss.activeVoxels));
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> u(-0.1, 0.9);
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    const V3 x = v3(u(rng), u(rng), u(rng));
    if (member(root, x, true)) {
      ++inside;
      EXPECT_NEAR(a->distance(x), b->distance(x), 1e-3 * voxel) << x[0] << "," << x[1] << "," << x[2];
    }
  }
  EXPECT_GT(inside, 200);
}

TEST(Voxelize, BoxCornersAndEdgesStaySharp) {
  // Box corners at several sub-voxel offsets, including exactly on voxel centers. A mesher that
  // averages crossings (VolumeToMesh, inside levelSetRebuild) cuts such corners by up to 1.15
  // voxel. Here, at the voxel centers the grid is the exact distance (to 1% of a voxel), and
  // between them only trilinear interpolation of the kinked distance is left (< 1/2 voxel).
  const double voxel = 0.04;
  for (double f : {0.0, 0.01, 0.3, 0.5, 0.77, 0.99}) {
    const V3 lo = V3::filled(f * voxel), hi = v3(0.6 + 0.37 * f * voxel, 0.48, 0.52 + f * voxel);
    const auto exact = [&](const V3& x) { return boxDistance(lo, hi, x); };
    const CsgDomain<3> dom(box(lo, hi));
    VoxelizeOptions o;
    o.voxelSize = voxel;
    o.bandWidth = 0.2;
    const auto grid = voxelizeDomain(dom, o);
    double lattice = 0, between = 0;
    for (int corner = 0; corner < 8; ++corner) {
      V3 c, dir;
      for (int k = 0; k < 3; ++k) {
        c[k] = (corner >> k) & 1 ? hi[k] : lo[k];
        dir[k] = (corner >> k) & 1 ? 1 : -1;
      }
      lattice = std::max(lattice, latticeError(*grid, c, voxel, 4, exact));
      for (double t = 0.25; t <= 4; t += 0.25) {
        // Outside along the diagonal, and near an edge parallel to z.
        const V3 a = c + (t * voxel / std::sqrt(3.0)) * dir;
        V3 e = c + (t * voxel / std::sqrt(2.0)) * dir;
        e[2] = c[2] - dir[2] * 0.1;
        for (const V3& x : {a, e})
          between = std::max(between, std::abs(sampleSignedDistance(*grid, x) - exact(x)) / voxel);
      }
    }
    EXPECT_LT(lattice, 0.01) << "offset " << f;
    EXPECT_LT(between, 0.5) << "offset " << f;
  }
}

TEST(Voxelize, BoxMinusBoxConcaveCorner) {
  // A notch: three concave edges and a concave corner, checked against brute force, and against
  // the closed form near the corner.
  const V3 c = v3(0.51, 0.49, 0.503);
  const CsgNode<3> root = op(CsgOp::Difference, {box(v3(0, 0, 0), v3(1, 1, 1)), box(c, v3(1.5, 1.5, 1.5))});
  const double voxel = 0.03, band = 0.08;
  const BruteForceBoundary truth(root, voxel / 5, band + 10 * voxel);
  const auto r = checkGrid(root, [&](const V3& x) { return truth.signedDistance(x); }, voxel, band,
                           kSamples, 11);
  std::printf("box - box voxel %g: %d in band, max error %.3f voxel\n", voxel, r.inBand,
              r.maxError);
  // Near the corner (within 0.2): outside (in the notch) the distance to the nearest notch face;
  // inside the distance to the nearest of the three notch faces (quarter planes).
  const auto exact = [&](const V3& x) {
    if (x[0] > c[0] && x[1] > c[1] && x[2] > c[2])
      return std::min({x[0] - c[0], x[1] - c[1], x[2] - c[2]});
    double best = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      double s = (x[a] - c[a]) * (x[a] - c[a]);
      for (int b = 0; b < 3; ++b)
        if (b != a) s += std::pow(std::max(c[b] - x[b], 0.0), 2);
      best = std::min(best, std::sqrt(s));
    }
    return -best;
  };
  const CsgDomain<3> dom(root);
  VoxelizeOptions o;
  o.voxelSize = voxel;
  o.bandWidth = band;
  const auto grid = voxelizeDomain(dom, o);
  EXPECT_LT(latticeError(*grid, c, voxel, 3, exact), 0.01);
  for (double t = 0.25; t <= 2.5; t += 0.25) {
    const V3 x = c - (t * voxel / std::sqrt(3.0)) * V3::filled(1);
    EXPECT_NEAR(sampleSignedDistance(*grid, x), -t * voxel, 0.5 * voxel) << t;
  }
}

TEST(Voxelize, TouchingBoxesLeaveNoInnerSurface) {
  // Two boxes sharing the face x = 0.5, on a voxel plane (1/16 is exact in float: the values
  // there are exactly 0): the union is the unit box. The shared face is inside (closed
  // membership), not a surface.
  const double voxel = 0.0625;
  const V3 lo = v3(0, 0, 0), hi = v3(1, 1, 1);
  const CsgNode<3> uni = op(CsgOp::Union, {box(lo, v3(0.5, 1, 1)), box(v3(0.5, 0, 0), hi)});
  const auto r = checkGrid(uni, [&](const V3& x) { return boxDistance(lo, hi, x); }, voxel, 0.1,
                           3000, 12);
  EXPECT_GT(r.inBand, 0);
  // Cutting a box flush with another: the remaining half has a real face there.
  const CsgNode<3> diff = op(CsgOp::Difference, {box(lo, hi), box(v3(0.5, -1, -1), v3(2, 2, 2))});
  checkGrid(diff, [&](const V3& x) { return boxDistance(lo, v3(0.5, 1, 1), x); }, voxel, 0.1, 3000, 13);
}

TEST(Voxelize, BoxMinusSphereMatchesClosedFormsAwayFromCreases) {
  // Inside the dent's spherical cap region (directly under the dent, far from the crease circle)
  // the distance is the sphere's; near the bottom face it is the face's. Closed forms, no samples.
  const V3 c = v3(0.5, 0.5, 1.0);
  const double rad = 0.35, voxel = 0.02;
  const CsgDomain<3> dom(op(CsgOp::Difference, {box(v3(0, 0, 0), v3(1, 1, 1)), sphere(c, rad)}));
  VoxelizeOptions o;
  o.voxelSize = voxel;
  o.bandWidth = 0.05;
  const auto grid = voxelizeDomain(dom, o);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 2000; ++i) {
    // Under the dent: x within 0.15 of the axis, depth below the sphere bottom (z = 0.65).
    const V3 a = v3(0.5 + 0.15 * u(rng), 0.5 + 0.15 * u(rng), 0.65 + 0.05 * u(rng));
    EXPECT_NEAR(sampleSignedDistance(*grid, a), -sphereDistance(c, rad, a), voxel);
    // Near the bottom face, away from the sides.
    const V3 b = v3(0.5 + 0.3 * u(rng), 0.5 + 0.3 * u(rng), 0.05 * u(rng));
    EXPECT_NEAR(sampleSignedDistance(*grid, b), -b[2], voxel);  // both sides of the face
  }
}

TEST(Voxelize, AnalyticBandsOfRandomScenesMatchBruteForce) {
  // Random boxes minus spheres and box-sphere intersections (exactInside), thin exterior band:
  // the analytic band against brute-force distances (checkGrid: inside within a voxel, outside
  // never above the distance: where a sphere meets a face at a shallow angle signedBound is far
  // below it, e.g. 0.046 at 0.158), and exact inside at the voxels (the sampled distance is
  // within a fifth of a voxel above it).
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> u(0, 1);
  const double voxel = 0.03, band = 0.09;
  int scenes = 0;
  for (int t = 0; t < 8; ++t) {
    const V3 lo = v3(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    const V3 hi = v3(0.6 + 0.4 * u(rng), 0.6 + 0.4 * u(rng), 0.6 + 0.4 * u(rng));
    const V3 c = v3(u(rng), u(rng), u(rng));
    const double r = 0.15 + 0.3 * u(rng);
    const CsgNode<3> root = t % 2 ? op(CsgOp::Difference, {box(lo, hi), sphere(c, r)})
                                  : op(CsgOp::Intersection, {box(lo, hi), sphere(c, r + 0.3)});
    const CsgDomain<3> dom(root);
    ASSERT_TRUE(dom.exactInside());
    if (dom.bounds().empty()) continue;
    SCOPED_TRACE("scene " + std::to_string(t));
    const BruteForceBoundary truth(root, voxel / 5, band + 10 * voxel);
    const auto check = checkGrid(root, [&](const V3& x) { return truth.signedDistance(x); }, voxel, band,
                                 kSamples / 2, 70 + unsigned(t), voxel, Outside::LowerBound);
    const BoundaryDistance<3>& grid = *check.grid;
    EXPECT_EQ(check.stats.method, VoxelizeMethod::Analytic);
    int inside = 0;
    for (int k = 0; k < 3000; ++k) {
      const V3 x = voxel * v3(std::round(u(rng) / voxel), std::round(u(rng) / voxel), std::round(u(rng) / voxel));
      const double d = truth.signedDistance(x);
      if (!(d < -voxel && d > -(band - voxel))) continue;
      ++inside;
      const double g = sampleSignedDistance(grid, x);
      EXPECT_LE(d, g + 1e-6) << x[0] << "," << x[1] << "," << x[2];
      EXPECT_GE(d, g - 0.2 * voxel) << x[0] << "," << x[1] << "," << x[2];
    }
    EXPECT_GT(inside, 20);
    ++scenes;
    std::printf("random analytic scene %d: max error %.3f voxel in the band\n", t, check.maxError);
  }
  EXPECT_GE(scenes, 6);
}

TEST(Voxelize, UnionOfTwoSpheres) {
  const V3 c1 = v3(-0.25, 0, 0), c2 = v3(0.3, 0.1, 0);
  const double r1 = 0.4, r2 = 0.35;
  const CsgNode<3> root = op(CsgOp::Union, {sphere(c1, r1), sphere(c2, r2)});
  const double voxel = 0.03, band = 0.08;
  const BruteForceBoundary truth(root, voxel / 5, band + 10 * voxel);
  // Outside the union the distance is the min of the two spheres' (closed form); inside,
  // brute force (the union's interior distance is not the min near the neck).
  const auto r = checkGrid(
      root,
      [&](const V3& x) {
        const double outside = std::min(sphereDistance(c1, r1, x), sphereDistance(c2, r2, x));
        return outside > 0 ? outside : truth.signedDistance(x);
      },
      voxel, band, kSamples, 5);
  std::printf("sphere + sphere voxel %g: %d in band, max error %.3f voxel\n", voxel, r.inBand,
              r.maxError);
}

TEST(Voxelize, IntersectionOfBoxAndSphere) {
  const CsgNode<3> root =
      op(CsgOp::Intersection, {box(v3(-0.4, -0.4, -0.4), v3(0.4, 0.4, 0.4)), sphere(v3(0, 0, 0), 0.5)});
  const double voxel = 0.03, band = 0.08;
  const BruteForceBoundary truth(root, voxel / 5, band + 10 * voxel);
  const CsgDomain<3> dom(root);
  const auto r = checkGrid(
      root,
      [&](const V3& x) {
        // Inside an intersection the distance is exactly max of the (negative) signed distances;
        // outside, brute force.
        const double v = dom.signedBound(x);
        return v <= 0 ? v : truth.signedDistance(x);
      },
      voxel, band, kSamples, 6);
  std::printf("box * sphere voxel %g: %d in band, max error %.3f voxel\n", voxel, r.inBand,
              r.maxError);
}

TEST(Voxelize, ThinSlabInsideBandLimitedByDomain) {
  // 0.1 thick: the interior distance never exceeds 0.05 < band; it must still be exact there.
  const V3 lo = v3(0, 0, 0), hi = v3(0.6, 0.6, 0.1);
  const double voxel = 0.02;
  const auto r = checkGrid(box(lo, hi), [&](const V3& x) { return boxDistance(lo, hi, x); }, voxel,
                           0.1, kSamples, 7);
  EXPECT_GT(r.inBand, 0);
}

TEST(Voxelize, AnalyticGridAcrossTheOriginIsItsTranslate) {
  // A box minus a sphere centred at the origin, and the same moved by 40 voxels on each axis: the
  // analytic grid reads the same distances at corresponding points, and takes about the same
  // memory (its indices start at 0 whatever the domain's position: a grid across index 0 took an
  // upper internal node, 256 KiB, per octant, 8 here). Dyadic sizes: both grids' voxels see the
  // same coordinates relative to the domain, to the bit.
  const double voxel = 1.0 / 64, band = 3 * voxel;
  const V3 shift = v3(40 * voxel, 40 * voxel, 40 * voxel);
  const auto grid = [&](const V3& t) {
    const CsgDomain<3> dom(op(CsgOp::Difference, {box(v3(-0.5, -0.5, -0.5) + t, v3(0.5, 0.5, 0.5) + t),
                                                  sphere(v3(0, 0, 0.5) + t, 0.3)}));
    VoxelizeStats st;
    auto g = voxelizeDomain(dom, bandOptions(voxel, band, 2 * voxel), &st);
    EXPECT_EQ(st.method, VoxelizeMethod::Analytic);
    return std::make_pair(g, st);
  };
  const auto [across, acrossStats] = grid(v3(0, 0, 0));
  const auto [moved, movedStats] = grid(shift);
  EXPECT_EQ(acrossStats.activeVoxels, movedStats.activeVoxels);
  EXPECT_LT(double(acrossStats.memoryBytes), 1.1 * double(movedStats.memoryBytes));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.55, 0.55);
  for (int k = 0; k < 2000; ++k) {
    const V3 x = v3(u(rng), u(rng), u(rng));
    EXPECT_NEAR(sampleSignedDistance(*across, x), sampleSignedDistance(*moved, x + shift), 1e-6)
        << x[0] << "," << x[1] << "," << x[2];
  }
}

/// The grid of the cube [-1, 1]^3: voxel 0.05, band 0.1.
std::shared_ptr<const BoundaryDistance<3>> cubeGrid() {
  const CsgDomain<3> dom(box(v3(-1, -1, -1), v3(1, 1, 1)));
  VoxelizeOptions o;
  o.voxelSize = 0.05;
  o.bandWidth = 0.1;
  return voxelizeDomain(dom, o);
}

TEST(Voxelize, WorkAlongsideRunsOnceOnTheCallingThreadAndChangesNoValue) {
  // The analytic method and the mesh method (a union), each with work alongside, with work
  // alongside that throws (the exception comes through once the load ends), and without.
  const CsgNode<3> roots[] = {
      op(CsgOp::Difference, {box(v3(0, 0, 0), v3(1, 0.8, 0.6)), sphere(v3(0.5, 0.4, 0.6), 0.3)}),
      op(CsgOp::Union, {box(v3(0, 0, 0), v3(0.6, 0.4, 0.5)), sphere(v3(0.6, 0.4, 0.25), 0.22)})};
  for (const CsgNode<3>& root : roots) {
    const CsgDomain<3> dom(root);
    const VoxelizeOptions o = bandOptions(0.025, 0.1, 0.05);
    // First, so that in a test process of its own the first call is the one that loads OpenVDB.
    EXPECT_THROW(voxelizeDomain(dom, o, nullptr, [] { throw LimitError("alongside"); }), LimitError);
    int calls = 0;
    std::thread::id ranOn;
    VoxelizeStats withStats, withoutStats;
    const auto with = voxelizeDomain(dom, o, &withStats, [&] {
      ++calls;
      ranOn = std::this_thread::get_id();
    });
    EXPECT_EQ(calls, 1);
    EXPECT_EQ(ranOn, std::this_thread::get_id());
    const auto without = voxelizeDomain(dom, o, &withoutStats);
    EXPECT_EQ(withStats.method, dom.exactInside() ? VoxelizeMethod::Analytic : VoxelizeMethod::Mesh);
    EXPECT_EQ(withStats.activeVoxels, withoutStats.activeVoxels);
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> u(-0.1, 1.1);
    for (int i = 0; i < 500; ++i) {
      const V3 x = v3(u(rng), u(rng), u(rng));
      EXPECT_EQ(with->distance(x), without->distance(x)) << x[0] << "," << x[1] << "," << x[2];
    }
  }
}

TEST(Voxelize, DeepInsideReadsReach) {
  const auto grid = cubeGrid();
  EXPECT_EQ(grid->distance(v3(0, 0, 0)), grid->reach());
  EXPECT_LT(sampleSignedDistance(*grid, v3(0, 0, 0)), 0);
  EXPECT_NEAR(grid->distance(v3(0.95, 0, 0)), 0.05, 0.05);
}

/// The grid's bounds of distance() over the box, and the default's (centre and sqrt(3)).
struct BoxBounds {
  double lo, hi, defaultLo, defaultHi;
};

BoxBounds boundsOf(const BoundaryDistance<3>& grid, const AABB<3>& box) {
  BoxBounds b;
  grid.bounds(box, b.lo, b.hi);
  grid.BoundaryDistance<3>::bounds(box, b.defaultLo, b.defaultHi);
  return b;
}

TEST(Voxelize, BoundsOverBoxesHoldTheSampledDistances) {
  // Random boxes from a tenth of a voxel to a third of the domain, across the band, deep inside
  // and outside, over boxes minus spheres and unions of boxes (analytic and rebuilt bands): every
  // distance() sampled in the box (a 7^3 lattice with its corners, and random points) lies in
  // the bounds, which are never looser than the default's.
  std::mt19937_64 rng(83);
  std::uniform_real_distribution<double> u(0, 1);
  const double voxel = 0.025;
  for (int t = 0; t < 6; ++t) {
    const V3 lo = v3(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng));
    const V3 hi = v3(0.6 + 0.4 * u(rng), 0.6 + 0.4 * u(rng), 0.6 + 0.4 * u(rng));
    const CsgNode<3> root =
        t % 2 ? op(CsgOp::Difference, {box(lo, hi), sphere(v3(u(rng), u(rng), u(rng)), 0.1 + 0.2 * u(rng))})
              : op(CsgOp::Union, {box(lo, hi), box(v3(0.4, 0.4, 0.4), v3(1.2, 0.7 + 0.3 * u(rng), 0.9))});
    const CsgDomain<3> dom(root);
    VoxelizeOptions o;
    o.voxelSize = voxel;
    o.bandWidth = 4 * voxel;
    const auto grid = voxelizeDomain(dom, o);
    SCOPED_TRACE("scene " + std::to_string(t));
    int tighter = 0;
    for (int k = 0; k < 300; ++k) {
      const double side = voxel * std::pow(10.0, -1 + 2.6 * u(rng));
      const V3 c = v3(-0.2 + 1.5 * u(rng), -0.2 + 1.5 * u(rng), -0.2 + 1.5 * u(rng));
      const AABB<3> b{c, c + v3(side, side * (0.5 + u(rng)), side * (0.5 + u(rng)))};
      const BoxBounds bb = boundsOf(*grid, b);
      ASSERT_LE(bb.lo, bb.hi);
      EXPECT_GE(bb.lo, bb.defaultLo);
      EXPECT_LE(bb.hi, bb.defaultHi);
      tighter += bb.lo > bb.defaultLo + voxel;
      auto check = [&](const V3& x) {
        const double d = grid->distance(x);
        EXPECT_GE(d, bb.lo) << "box side " << side << " at " << x[0] << "," << x[1] << "," << x[2];
        EXPECT_LE(d, bb.hi) << "box side " << side << " at " << x[0] << "," << x[1] << "," << x[2];
      };
      for (int i = 0; i <= 6; ++i)
        for (int j = 0; j <= 6; ++j)
          for (int l = 0; l <= 6; ++l)
            check(b.lo + v3(i / 6.0 * (b.hi[0] - b.lo[0]), j / 6.0 * (b.hi[1] - b.lo[1]), l / 6.0 * (b.hi[2] - b.lo[2])));
      for (int i = 0; i < 50; ++i)
        check(b.lo + v3(u(rng) * (b.hi[0] - b.lo[0]), u(rng) * (b.hi[1] - b.lo[1]), u(rng) * (b.hi[2] - b.lo[2])));
    }
    EXPECT_GT(tighter, 10);  // the grid's samples decide for boxes of a few voxels and more
  }
}

/// The unit box minus a sphere, voxelized with this band.
std::shared_ptr<const BoundaryDistance<3>> unitBoxMinusSphereGrid(const V3& centre, double radius, double voxelSize,
                                                                  double bandWidth = 0.1) {
  const CsgDomain<3> dom(op(CsgOp::Difference, {box(v3(0, 0, 0), v3(1, 1, 1)), sphere(centre, radius)}));
  VoxelizeOptions o;
  o.voxelSize = voxelSize;
  o.bandWidth = bandWidth;
  return voxelizeDomain(dom, o);
}

TEST(Voxelize, BoundsOverBoxesAreTheirStencilsSampleRange) {
  // Boxes of 4 to 60 voxels a side at random offsets (across leaf nodes of 8^3 voxels, whole, in rows
  // and in parts): the bounds are those of the least and the largest |sample| of the stencil
  // (the samples from floor(lo / h) to floor(hi / h) + 1, each read one by one at its voxel),
  // none below where the samples change sign, tightened by the default's.
  std::mt19937_64 rng(89);
  std::uniform_real_distribution<double> u(0, 1);
  const double voxel = 0.02;
  const auto grid = unitBoxMinusSphereGrid(v3(0.5, 0.5, 1), 0.3, voxel, 20 * voxel);
  for (int t = 0; t < 200; ++t) {
    const double side = voxel * (4.5 + 35 * u(rng));  // within kMostLeafNodes
    const V3 c = v3(-0.1 + 1.1 * u(rng), -0.1 + 1.1 * u(rng), -0.1 + 1.1 * u(rng));
    const AABB<3> b{c, c + v3(side, side * (0.5 + u(rng)), side * (0.5 + u(rng)))};
    std::array<int, 3> first, last;
    for (int k = 0; k < 3; ++k) {
      first[k] = int(std::floor(b.lo[k] / voxel));
      last[k] = int(std::floor(b.hi[k] / voxel)) + 1;
    }
    double least = std::numeric_limits<double>::infinity(), largest = 0;
    bool negative = false, positive = false;
    for (int i = first[0]; i <= last[0]; ++i)
      for (int j = first[1]; j <= last[1]; ++j)
        for (int l = first[2]; l <= last[2]; ++l) {
          const double v = sampleSignedDistance(*grid, v3(i * voxel, j * voxel, l * voxel));
          negative |= v < 0;
          positive |= v > 0;
          least = std::min(least, std::abs(v));
          largest = std::max(largest, std::abs(v));
        }
    const BoxBounds bb = boundsOf(*grid, b);
    SCOPED_TRACE("box " + std::to_string(t) + " side " + std::to_string(side / voxel) + " voxels");
    const double tolerance = 1e-5 * grid->reach();  // the bounds' rounding margin, a sample's read
    EXPECT_NEAR(bb.hi, std::min(bb.defaultHi, largest), tolerance);
    EXPECT_NEAR(bb.lo, negative && positive ? bb.defaultLo : std::max(bb.defaultLo, std::min(grid->reach(), least)),
                tolerance);
  }
}

TEST(Voxelize, BoundsFarFromTheBoundaryReadReach) {
  // A box of the band's size deep inside: the default (centre's distance, reach, less sqrt(3)
  // half-diagonals) finds nothing; the samples, all at reach, bound the distance exactly.
  const auto grid = cubeGrid();
  const BoxBounds deep = boundsOf(*grid, AABB<3>{v3(-0.3, -0.3, -0.3), v3(0.3, 0.3, 0.3)});
  EXPECT_EQ(deep.defaultLo, 0);
  EXPECT_NEAR(deep.lo, grid->reach(), 2e-6 * grid->reach());  // kRounding
  EXPECT_EQ(deep.hi, grid->reach());
  // Across the boundary the samples change sign: nothing above 0.
  EXPECT_EQ(boundsOf(*grid, AABB<3>{v3(0.9, 0, 0), v3(1.1, 0.1, 0.1)}).lo, 0);
}

TEST(Voxelize, SmallSphereBelowNyquistIsStillSeen) {
  // Radius 1.2 voxels: createLevelSetSphere would drop it; the hole must still show.
  const double voxel = 0.05;
  const CsgDomain<3> dom(
      op(CsgOp::Difference, {box(v3(-1, -1, -1), v3(1, 1, 1)), sphere(v3(0.01, 0.02, 0.0), 1.2 * voxel)}));
  VoxelizeOptions o;
  o.voxelSize = voxel;
  o.bandWidth = 0.1;
  const auto grid = voxelizeDomain(dom, o);
  EXPECT_LT(grid->distance(v3(0.01, 0.02, 0.0)), 2.5 * voxel);
  EXPECT_LT(grid->distance(v3(0.2, 0.02, 0.0)), 0.2);
}

TEST(Voxelize, EmptyDomainReadsReachEverywhere) {
  const CsgDomain<3> dom(op(CsgOp::Intersection, {box(v3(0, 0, 0), v3(1, 1, 1)),
                                                  box(v3(2, 2, 2), v3(3, 3, 3))}));
  VoxelizeOptions o;
  o.voxelSize = 0.05;
  o.bandWidth = 0.1;
  VoxelizeStats st;
  const auto grid = voxelizeDomain(dom, o, &st);
  EXPECT_EQ(st.estimatedVoxels, 0u);
  EXPECT_EQ(st.activeVoxels, 0u);
  EXPECT_EQ(grid->distance(v3(0.5, 0.5, 0.5)), grid->reach());
  EXPECT_GT(sampleSignedDistance(*grid, v3(0.5, 0.5, 0.5)), 0);
}

/// n points uniform in the cube [lo, hi]^3.
std::vector<V3> uniformPoints(std::uint64_t seed, int n, double lo, double hi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  std::vector<V3> pts;
  for (int i = 0; i < n; ++i) pts.push_back(v3(u(rng), u(rng), u(rng)));
  return pts;
}

TEST(Voxelize, ConcurrentReadsAgree) {
  const auto grid = unitBoxMinusSphereGrid(v3(0.5, 0.5, 0.5), 0.4, 0.04);
  const std::vector<V3> pts = uniformPoints(8, 20000, -0.2, 1.2);
  std::vector<double> serial(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) serial[i] = grid->distance(pts[i]);
  std::vector<std::vector<double>> par(4, std::vector<double>(pts.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (size_t i = 0; i < pts.size(); ++i) par[t][(i + 5000 * t) % pts.size()] =
          grid->distance(pts[(i + 5000 * t) % pts.size()]);
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < 4; ++t) EXPECT_EQ(par[t], serial);
}

// Queries in a row from one block of voxels read a dense copy of it (a window); scattered ones
// read the tree. Both must give the same samples, also across the grid's leaf nodes.
TEST(Voxelize, ClusteredScatteredAndBatchedReadsAgree) {
  const auto grid = unitBoxMinusSphereGrid(v3(0.5, 0.5, 1), 0.3, 0.02);
  std::vector<V3> pts = uniformPoints(11, 30000, -0.1, 1.1);
  // Points on the faces between leaf nodes (every 8 voxels): their samples straddle two.
  for (const V3& p : uniformPoints(12, 3000, -0.1, 1.1))
    pts.push_back(v3(8 * 0.02 * std::floor(p[0] / 0.16) + 0.0199, p[1], p[2]));
  std::vector<double> scattered(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) scattered[i] = grid->distance(pts[i]);
  // Clustered: by block of 16 voxels, each block's points in a row.
  std::vector<size_t> order(pts.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto blockOf = [&](const V3& x) {
    std::array<long, 3> b;
    for (int k = 0; k < 3; ++k) b[k] = long(std::floor(x[k] / (16 * 0.02)));
    return b;
  };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return blockOf(pts[a]) < blockOf(pts[b]); });
  std::vector<double> clustered(pts.size());
  for (const size_t i : order) clustered[i] = grid->distance(pts[i]);
  EXPECT_EQ(clustered, scattered);
  // distances() of the points in clustered order, in runs of 1 to 27 (a leaf's candidates).
  std::vector<V3> inOrder(pts.size());
  for (size_t i = 0; i < order.size(); ++i) inOrder[i] = pts[order[i]];
  std::vector<double> batched(pts.size());
  for (size_t first = 0, run = 1; first < pts.size(); first += run, run = run % 27 + 1)
    grid->distances(inOrder.data() + first, std::min(run, pts.size() - first), batched.data() + first);
  for (size_t i = 0; i < order.size(); ++i) ASSERT_EQ(batched[i], scattered[order[i]]) << "point " << order[i];
  int inBand = 0;
  for (const double d : scattered) inBand += d < grid->reach();
  EXPECT_GT(inBand, 3000);
}

TEST(Voxelize, EstimateFormula) {
  const CsgDomain<3> unitBox(box(v3(0, 0, 0), v3(1, 1, 1)));
  // Surface 6 x band thickness 2*0.05 / voxel^3 1e-6 = 6e5, below the expanded box's 112^3.
  EXPECT_EQ(estimateBandVoxels(unitBox, 0.01, 0.05), 600000u);
  // A thin plate: 2.04 * 0.1 / 1e-6 = 204000 is more than the expanded bounding box's voxels,
  // (1.1/0.01 + 1)^2 * (0.11/0.01 + 1) ~ 111^2 * 12 = 147852 (up to a voxel per axis).
  const CsgDomain<3> plate(box(v3(0, 0, 0), v3(1, 1, 0.01)));
  const auto est = estimateBandVoxels(plate, 0.01, 0.05);
  EXPECT_LT(est, 204000u);
  EXPECT_GE(est, 111u * 111u * 12u);
  EXPECT_LE(est, 113u * 113u * 14u);
  // Empty domain: nothing to store.
  const CsgDomain<3> none(op(CsgOp::Intersection, {box(v3(0, 0, 0), v3(1, 1, 1)),
                                                   box(v3(2, 2, 2), v3(3, 3, 3))}));
  EXPECT_EQ(estimateBandVoxels(none, 0.01, 0.05), 0u);
}

TEST(Voxelize, LimitErrorMessage) {
  const CsgDomain<3> unitBox(box(v3(0, 0, 0), v3(1, 1, 1)));
  VoxelizeOptions o;
  o.voxelSize = 0.001;
  o.bandWidth = 0.1;
  try {
    voxelizeDomain(unitBox, o);
    FAIL() << "no LimitError";
  } catch (const LimitError& e) {
    EXPECT_STREQ(e.what(),
                 "the distance grid would need about 1.2e9 voxels (voxel size 0.001, band 0.1), "
                 "more than the limit 4e8; raise grid.voxel_size");
  }
  o.bandWidth = 0.05;
  try {
    voxelizeDomain(unitBox, o);
    FAIL() << "no LimitError";
  } catch (const LimitError& e) {
    EXPECT_STREQ(e.what(),
                 "the distance grid would need about 6e8 voxels (voxel size 0.001, band 0.05), "
                 "more than the limit 4e8; raise grid.voxel_size");
  }
  // A custom limit.
  o.voxelSize = 0.05;
  o.maxVoxels = 1000;
  try {
    voxelizeDomain(unitBox, o);
    FAIL() << "no LimitError";
  } catch (const LimitError& e) {
    EXPECT_STREQ(e.what(),
                 "the distance grid would need about 4800 voxels (voxel size 0.05, band 0.05), "
                 "more than the limit 1000; raise grid.voxel_size");
  }
  o.maxVoxels = 4800;
  EXPECT_NO_THROW(voxelizeDomain(unitBox, o));
}

TEST(Voxelize, InvalidArguments) {
  const CsgDomain<3> unitBox(box(v3(0, 0, 0), v3(1, 1, 1)));
  auto expectInvalid = [&](double voxel, double band, const std::string& message, double exterior = 0) {
    VoxelizeOptions o;
    o.voxelSize = voxel;
    o.bandWidth = band;
    o.exteriorBandWidth = exterior;
    try {
      voxelizeDomain(unitBox, o);
      FAIL() << "no invalid_argument for " << voxel << ", " << band;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(e.what(), message);
    }
  };
  expectInvalid(0, 0.1, "voxel size must be positive, got 0");
  expectInvalid(-0.01, 0.1, "voxel size must be positive, got -0.01");
  expectInvalid(std::nan(""), 0.1, "voxel size must be positive, got nan");
  expectInvalid(INFINITY, 0.1, "voxel size must be finite, got inf");
  expectInvalid(0.01, 0, "band width must be positive, got 0");
  expectInvalid(0.01, -1, "band width must be positive, got -1");
  expectInvalid(0.01, 0.1, "exterior band width must be finite and >= 0, got -0.1", -0.1);
  expectInvalid(0.01, 0.1, "exterior band width must be finite and >= 0, got inf", INFINITY);

  struct NotAGrid : BoundaryDistance<3> {
    double distance(const V3&) const override { return 0; }
    double reach() const override { return 1; }
  } notAGrid;
  EXPECT_THROW(sampleSignedDistance(notAGrid, v3(0, 0, 0)), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The local feature size estimate (estimateFeatureSize) against closed forms and brute force.

/// The lattice points of the estimate inside the domain (finite values), with their values.
struct LatticeSample {
  V3 x;
  double lfs;
};

std::vector<LatticeSample> interiorSamples(const FeatureSizeLattice& l) {
  std::vector<LatticeSample> out;
  const int side = FeatureSizeLattice::kBlockSide;
  for (int bz = 0; bz < l.blockCounts[2]; ++bz)
    for (int by = 0; by < l.blockCounts[1]; ++by)
      for (int bx = 0; bx < l.blockCounts[0]; ++bx)
        for (int o = 0; o < FeatureSizeLattice::kBlockPoints; ++o) {
          const std::array<int, 3> i{(l.firstBlock[0] + bx) * side + o % side,
                                     (l.firstBlock[1] + by) * side + (o / side) % side,
                                     (l.firstBlock[2] + bz) * side + o / (side * side)};
          const float v = l.at(i);
          if (std::isfinite(v)) out.push_back({l.voxelSize * v3(i[0], i[1], i[2]), v});
        }
  return out;
}

std::shared_ptr<const FeatureSizeLattice> estimate(const CsgNode<3>& root, double voxel, double reach,
                                                   FeatureSizeStats* stats = nullptr) {
  FeatureSizeOptions o;
  o.voxelSize = voxel;
  o.reach = reach;
  return estimateFeatureSize(CsgDomain<3>(root), o, stats);
}

TEST(FeatureSize, SlabIsHalfItsThicknessAcrossIt) {
  // A slab of thickness t: the medial axis is the mid-plane, lfs = t/2 everywhere (away from the
  // side faces, whose convex creases bring it down). Once on the lattice planes, once between.
  const double t = 0.05, voxel = t / 10;
  for (double shift : {0.0, 0.37 * voxel}) {
    SCOPED_TRACE(shift);
    FeatureSizeStats st;
    const auto l = estimate(box(v3(0, 0, shift), v3(1, 1, shift + t)), voxel, 0.1, &st);
    double worst = 0;
    int count = 0;
    for (const auto& s : interiorSamples(*l)) {
      if (std::min({s.x[0], 1 - s.x[0], s.x[1], 1 - s.x[1]}) < 1.5 * t) continue;
      ++count;
      worst = std::max(worst, std::abs(s.lfs - t / 2) / voxel);
    }
    std::printf("slab t=%g shift %g: %d points, max |lfs - t/2| %.3f voxel, thinnest %.5f, %llu medial\n", t, shift,
                count, worst, st.thinnestPart, (unsigned long long)st.medialPoints);
    EXPECT_GT(count, 100000);
    EXPECT_LT(worst, 1.0);
    EXPECT_NEAR(st.thinnestPart, t, voxel);
  }
}

TEST(FeatureSize, BallIsItsRadiusEverywhere) {
  // lfs(x) = dist to the center (the medial axis) + dist to the sphere = R.
  const V3 c = v3(0.013, -0.021, 0.008);
  const double r = 0.3, voxel = 0.02;
  FeatureSizeStats st;
  const auto l = estimate(sphere(c, r), voxel, 0.5, &st);
  double worst = 0, sum = 0;
  int count = 0;
  for (const auto& s : interiorSamples(*l)) {
    ++count;
    const double e = std::abs(s.lfs - r) / voxel;
    worst = std::max(worst, e);
    sum += e;
  }
  std::printf("ball r=%g voxel %g: %d points, max |lfs - R| %.3f voxel, mean %.3f, thinnest %.4f\n", r, voxel, count,
              worst, sum / count, st.thinnestPart);
  EXPECT_GT(count, 10000);
  EXPECT_LT(worst, 2.0);
  EXPECT_NEAR(st.thinnestPart, 2 * r, 2 * voxel);
}

/// Brute-force local feature size of a domain given by its exact distance to the boundary d(x)
/// (x inside): the medial axis sampled as the points of a fine lattice (step `step`) inside the
/// domain, farther than the differences' reach from the boundary, where the central-difference
/// gradient of d (over +-step) is clearly shorter than 1 (off the medial axis a distance function has
/// |grad d| = 1); lfs(x) = d(x) + the distance to the nearest such sample. Analytic distances
/// only: no mesh, no closest points, no lattice of the estimate.
class BruteForceFeatureSize {
 public:
  BruteForceFeatureSize(std::function<double(const V3&)> distance, const AABB<3>& box, double step)
      : distance_(std::move(distance)) {
    // Every lattice line across a sheet has a sample within step/2 of it, which the differences
    // over +-step straddle.
    const double eps = step;
    for (double z = box.lo[2] + step / 2; z < box.hi[2]; z += step)
      for (double y = box.lo[1] + step / 2; y < box.hi[1]; y += step)
        for (double x = box.lo[0] + step / 2; x < box.hi[0]; x += step) {
          const V3 p = v3(x, y, z);
          const double d = distance_(p);
          if (!(d > 1.5 * eps)) continue;  // outside, or too near the boundary for the differences
          V3 g;
          for (int k = 0; k < 3; ++k) {
            V3 a = p, b = p;
            a[k] += eps;
            b[k] -= eps;
            g[k] = (distance_(a) - distance_(b)) / (2 * eps);
          }
          if (norm(g) < 0.9) medial_.push_back(p);
        }
  }
  double lfs(const V3& x) const {
    double best = std::numeric_limits<double>::infinity();
    for (const V3& m : medial_) best = std::min(best, squaredNorm(m - x));
    return distance_(x) + std::sqrt(best);
  }
  size_t medialSamples() const { return medial_.size(); }

 private:
  std::function<double(const V3&)> distance_;
  std::vector<V3> medial_;
};

/// Compares the estimate at random lattice points inside the domain with the brute force
/// (clamped to reach); returns the errors in voxels, sorted.
std::vector<double> compareWithBruteForce(const FeatureSizeLattice& l, const BruteForceFeatureSize& truth,
                                          int samples, unsigned seed) {
  const std::vector<LatticeSample> pts = interiorSamples(l);
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<size_t> pick(0, pts.size() - 1);
  std::vector<double> errors;
  for (int i = 0; i < samples; ++i) {
    const LatticeSample& s = pts[pick(rng)];
    errors.push_back(std::abs(s.lfs - std::min(truth.lfs(s.x), l.reach)) / l.voxelSize);

  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

TEST(FeatureSize, BoxMinusSphereMatchesBruteForce) {
  // The block with a spherical hole of examples/block-with-hole.json (the sphere's center on the
  // top face: right-angled creases). Inside, d = min(distance to the box's faces, to the sphere).
  const V3 lo = v3(0, 0, 0), hi = v3(1, 1, 0.4), c = v3(0.5, 0.5, 0.4);
  const double r = 0.25, voxel = 0.0125;
  const auto distance = [&](const V3& x) {  // negative outside
    double d = sphereDistance(c, r, x);
    for (int k = 0; k < 3; ++k) d = std::min({d, x[k] - lo[k], hi[k] - x[k]});
    return d;
  };
  const auto l = estimate(op(CsgOp::Difference, {box(lo, hi), sphere(c, r)}), voxel, 0.3);
  const BruteForceFeatureSize truth(distance, AABB<3>{lo, hi}, voxel / 2);
  const std::vector<double> e = compareWithBruteForce(*l, truth, 400, 21);
  std::printf("box - sphere voxel %g: %zu medial samples; error median %.3f, p90 %.3f, p99 %.3f, max %.3f voxel\n", voxel,
              truth.medialSamples(), e[e.size() / 2], e[e.size() * 9 / 10], e[e.size() * 99 / 100], e.back());
  EXPECT_LT(e[e.size() * 9 / 10], 1.5);
  EXPECT_LT(e.back(), 4.0);
}

/// Distance from x (inside A or B) to the complement of the union of boxes A and B: the
/// complement is the union over face pairs of {beyond a face of A} and {beyond a face of B}.
double unionInsideDistance(const AABB<3>& a, const AABB<3>& b, const V3& x) {
  double best = std::numeric_limits<double>::infinity();
  for (int fa = 0; fa < 6; ++fa)
    for (int fb = 0; fb < 6; ++fb) {
      const int ka = fa / 2, kb = fb / 2;
      const bool upperA = fa % 2, upperB = fb % 2;
      const double pa = upperA ? a.hi[ka] : a.lo[ka], pb = upperB ? b.hi[kb] : b.lo[kb];
      // Beyond face fa: y[ka] >= pa (upper) or <= pa (lower); the gap along that axis:
      const double ga = upperA ? std::max(0.0, pa - x[ka]) : std::max(0.0, x[ka] - pa);
      const double gb = upperB ? std::max(0.0, pb - x[kb]) : std::max(0.0, x[kb] - pb);
      double d;
      if (ka != kb) {
        d = std::sqrt(ga * ga + gb * gb);
      } else if (upperA == upperB) {
        d = std::max(ga, gb);  // both half-lines of one axis point the same way: the farther
      } else {
        // An interval [lower, upper] of the axis, empty if the half-lines miss each other.
        const double lower = upperA ? pa : pb, upper = upperA ? pb : pa;
        if (lower > upper) continue;
        d = x[ka] < lower ? lower - x[ka] : x[ka] > upper ? x[ka] - upper : 0.0;
      }
      best = std::min(best, d);
    }
  return best;
}

TEST(FeatureSize, TwoBoxUnionMatchesBruteForce) {
  // An L-shaped step: a plate and a block on it, overlapping; concave creases along the step.
  const AABB<3> a{v3(0, 0, 0), v3(1, 0.6, 0.1)}, b{v3(0.5, 0, 0.05), v3(1, 0.6, 0.4)};
  const double voxel = 0.01;
  const auto l = estimate(op(CsgOp::Union, {box(a.lo, a.hi), box(b.lo, b.hi)}), voxel, 0.3);
  const auto distance = [&](const V3& x) {
    if (!a.contains(x) && !b.contains(x)) return -1.0;
    return unionInsideDistance(a, b, x);
  };
  AABB<3> both = a;
  both.extend(b);
  const BruteForceFeatureSize truth(distance, both, voxel / 2);
  const std::vector<double> e = compareWithBruteForce(*l, truth, 400, 22);
  std::printf("two-box union voxel %g: %zu medial samples; error median %.3f, p90 %.3f, p99 %.3f, max %.3f voxel\n",
              voxel, truth.medialSamples(), e[e.size() / 2], e[e.size() * 9 / 10], e[e.size() * 99 / 100], e.back());
  EXPECT_LT(e[e.size() * 9 / 10], 1.5);
  EXPECT_LT(e.back(), 4.0);
}

TEST(FeatureSize, IdenticalForAnyThreadCount) {
  // A wall exactly between lattice planes puts points equidistant from both sides: their closest
  // point must not depend on the threads of meshToVolume.
  const CsgNode<3> root = op(CsgOp::Difference, {box(v3(0, 0, 0), v3(0.6, 0.4, 0.2)),
                                                 box(v3(0.1, 0.1, 0.05), v3(0.5, 0.3, 0.15)),
                                                 sphere(v3(0.3, 0.2, 0.2), 0.08)});
  std::shared_ptr<const FeatureSizeLattice> one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = estimate(root, 0.01, 0.2);
  }
  const auto all = estimate(root, 0.01, 0.2);
  EXPECT_EQ(one->blockIndex, all->blockIndex);
  ASSERT_EQ(one->blocks.size(), all->blocks.size());
  size_t differ = 0;
  for (size_t b = 0; b < one->blocks.size(); ++b)
    for (int o = 0; o < FeatureSizeLattice::kBlockPoints; ++o)
      if (std::memcmp(&one->blocks[b][o], &all->blocks[b][o], sizeof(float)) != 0) ++differ;
  EXPECT_EQ(differ, 0u);
}

TEST(FeatureSize, DefaultVoxelSizeResolvesTheThinnestPart) {
  // Slab of thickness 0.05: 10 voxels across it when the floor is small, the floor's /2.5 when
  // that is coarser, and at least 4 voxels across it whatever the floor.
  const CsgDomain<3> slab(box(v3(0, 0, 0), v3(1, 1, 0.05)));
  const double fine = defaultFeatureSizeVoxelSize(slab, 0.001, 0.1, 400'000'000);
  // The first pass (voxel cbrt(0.05 / 2.5 10^5) = 0.0058) measures the thickness to a voxel.
  EXPECT_GE(fine, (0.05 - 0.0058) / 10);
  EXPECT_LE(fine, 0.05 / 10 * (1 + 1e-6));
  EXPECT_DOUBLE_EQ(defaultFeatureSizeVoxelSize(slab, 0.02, 0.1, 400'000'000), 0.02 / 2.5);
  EXPECT_LE(defaultFeatureSizeVoxelSize(slab, 1.0, 0.1, 400'000'000), 0.05 / 4);
  // A cube has no part thinner than itself within a band of 0.1: twice the band over 10.
  const CsgDomain<3> cube(box(v3(0, 0, 0), v3(1, 1, 1)));
  EXPECT_NEAR(defaultFeatureSizeVoxelSize(cube, 0.001, 0.1, 400'000'000), 0.02, 1e-12);
  EXPECT_THROW(defaultFeatureSizeVoxelSize(cube, 0, 0.1, 1000), std::invalid_argument);
  EXPECT_THROW(defaultFeatureSizeVoxelSize(cube, 0.01, -1, 1000), std::invalid_argument);
}

TEST(FeatureSize, LimitAndInvalidArguments) {
  const CsgDomain<3> unitBox(box(v3(0, 0, 0), v3(1, 1, 1)));
  FeatureSizeOptions o;
  o.voxelSize = 0.001;
  o.reach = 0.05;
  try {
    estimateFeatureSize(unitBox, o);
    FAIL() << "no LimitError";
  } catch (const LimitError& e) {
    EXPECT_STREQ(e.what(),
                 "the feature-size grid would need about 7.5e8 voxels (voxel size 0.001, reach 0.05), more than "
                 "the limit 4e8; raise grid.voxel_size");
  }
  auto expectInvalid = [&](double voxel, double reach, const std::string& message) {
    FeatureSizeOptions bad;
    bad.voxelSize = voxel;
    bad.reach = reach;
    try {
      estimateFeatureSize(unitBox, bad);
      FAIL() << "no invalid_argument for " << voxel << ", " << reach;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(e.what(), message);
    }
  };
  expectInvalid(0, 0.1, "voxel size must be positive and finite, got 0");
  expectInvalid(INFINITY, 0.1, "voxel size must be positive and finite, got inf");
  expectInvalid(0.01, -1, "reach must be positive and finite, got -1");
  // A plate thinner than the voxels has no lattice point inside.
  FeatureSizeOptions coarse;
  coarse.voxelSize = 0.1;
  coarse.reach = 0.2;
  const CsgDomain<3> plate(box(v3(0.01, 0.01, 0.01), v3(0.99, 0.99, 0.05)));
  try {
    estimateFeatureSize(plate, coarse);
    FAIL() << "no invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "no point of the feature-size lattice (voxel size 0.1) lies inside the domain; lower "
                           "grid.voxel_size");
  }
}

}  // namespace
}  // namespace wellspaced

TEST(OpenVdbModule, AMissingModuleIsAClearError) {
  try {
    wellspaced::openVdbModuleSymbol(reinterpret_cast<const void*>(&wellspaced::estimateBandVoxels),
                                    "libwellspaced_no_such_module.so", "anything");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("cannot load /", 0), 0u) << what;
    EXPECT_NE(what.find("/libwellspaced_no_such_module.so (the OpenVDB part of wellspaced): "), std::string::npos) << what;
  }
}

TEST(OpenVdbModule, TheVoxelizationModuleIsFoundBesideTheLibrary) {
  EXPECT_NE(wellspaced::openVdbModuleSymbol(reinterpret_cast<const void*>(&wellspaced::estimateBandVoxels),
                                            "libwellspaced_csg_openvdb.so", "wellspacedVoxelizeModule"),
            nullptr);
}
