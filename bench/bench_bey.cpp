// The paper's experiment (Bern-Eppstein-Yao: the Delaunay triangulation of n uniform random
// points has smallest angle Theta(1/sqrt(n)) in the plane): for n = 10^3 ... MAX_N, the smallest
// angle and the largest radius-edge ratio of the interior simplices (circumball inside the unit
// cube or square) for uniform Poisson points and for well-spaced points of the same count.
//   bench_bey [MAX_N] [THREADS] [SVG]    (defaults 1e6, all cores, bey.svg)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "wellspaced/certificate.h"
#include "wellspaced/mesh.h"
#include "wellspaced/poisson.h"
#include "wellspaced/svg_chart.h"
#include "wellspaced/wellspaced.h"

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Points per unit volume (area) of a generated set at constant spacing h, times h^d (measured at
/// n = 10^6): chooses h for about n points.
constexpr double kDensity3 = 0.54, kDensity2 = 0.56;

struct Row {
  int dimension = 3;
  double target = 0;
  std::size_t points = 0;
  std::string set;
  std::size_t interior = 0;
  double smallestAngle = 0, p1Angle = 0, largestRadiusEdge = 0, p99RadiusEdge = 0;
  double seconds = 0;
};

/// The quality of the interior triangles of a planar Delaunay triangulation in the unit square:
/// smallest angle (degrees) and radius-edge ratio R / shortest edge = 1 / (2 sin(smallest angle)).
void measureTriangles(const std::vector<wellspaced::Point3>& points, Row& row) {
  std::vector<std::array<double, 2>> plane(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) plane[i] = {points[i][0], points[i][1]};
  const wellspaced::TriMesh mesh = wellspaced::delaunayTriangulate(plane);
  std::vector<double> angles, ratios;
  for (const auto& t : mesh.triangles) {
    const auto &a = plane[t[0]], &b = plane[t[1]], &c = plane[t[2]];
    const double ab = std::hypot(b[0] - a[0], b[1] - a[1]), bc = std::hypot(c[0] - b[0], c[1] - b[1]),
                 ca = std::hypot(a[0] - c[0], a[1] - c[1]);
    const double twiceArea = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
    const double radius = ab * bc * ca / (2 * twiceArea);
    // Circumcenter, relative to a.
    const double ux = b[0] - a[0], uy = b[1] - a[1], vx = c[0] - a[0], vy = c[1] - a[1];
    const double d = 2 * (ux * vy - uy * vx);
    const double cx = a[0] + (vy * (ux * ux + uy * uy) - uy * (vx * vx + vy * vy)) / d;
    const double cy = a[1] + (ux * (vx * vx + vy * vy) - vx * (ux * ux + uy * uy)) / d;
    if (std::min({cx, 1 - cx, cy, 1 - cy}) < radius) continue;  // circumdisk not inside the square
    const double shortest = std::min({ab, bc, ca});
    ratios.push_back(radius / shortest);
    // The smallest angle is opposite the shortest edge: sin = shortest / (2 R).
    angles.push_back(std::asin(std::min(1.0, shortest / (2 * radius))) * 180 / M_PI);
  }
  row.interior = angles.size();
  std::sort(angles.begin(), angles.end());
  std::sort(ratios.begin(), ratios.end());
  if (angles.empty()) return;
  row.smallestAngle = angles.front();
  row.p1Angle = angles[std::size_t(std::ceil(0.01 * double(angles.size()))) - 1];
  row.largestRadiusEdge = ratios.back();
  row.p99RadiusEdge = ratios[std::size_t(std::ceil(0.99 * double(ratios.size()))) - 1];
}

void measureTets(const wellspaced::Scene& scene, const std::vector<wellspaced::Point3>& points, int threads, Row& row) {
  const wellspaced::DelaunayQuality q =
      wellspaced::delaunayQuality(wellspaced::delaunayTetrahedralize(points, threads), *scene.geometry3.domain, 5);
  row.interior = q.interiorTets;
  row.smallestAngle = q.dihedralMin;
  row.p1Angle = q.dihedralP1;
  row.largestRadiusEdge = q.radiusEdgeMax;
  row.p99RadiusEdge = q.radiusEdgeP99;
}

/// Well-spaced points of about n in the unit cube (square), then Poisson points of the same count.
std::vector<Row> runCount(int dimension, double n, int threads) {
  const double h = dimension == 3 ? std::cbrt(kDensity3 / n) : std::sqrt(kDensity2 / n);
  const std::string json =
      dimension == 3 ? R"({"domain": {"box": {"min": [0,0,0], "max": [1,1,1]}}, "spacing": {"constant": )" +
                           std::to_string(h) + "}}"
                     : R"({"dimension": 2, "domain": {"box": {"min": [0,0], "max": [1,1]}}, "spacing": {"constant": )" +
                           std::to_string(h) + "}}";
  wellspaced::Scene scene = wellspaced::parseScene(json, "bey");
  wellspaced::GenerateOptions options;
  options.threads = threads;
  std::vector<Row> rows(2);
  auto t0 = Clock::now();
  const wellspaced::SeedSet spaced = wellspaced::generate(scene, options);
  const wellspaced::SeedSet poisson = wellspaced::poissonSample(scene, spaced.report, spaced.points.size(), 1);
  const struct {
    const wellspaced::SeedSet& seeds;
    const char* name;
  } sets[] = {{poisson, "poisson"}, {spaced, "well-spaced"}};
  for (int s = 0; s < 2; ++s) {
    Row& row = rows[s];
    row.dimension = dimension;
    row.target = n;
    row.points = sets[s].seeds.points.size();
    row.set = sets[s].name;
    if (dimension == 3)
      measureTets(scene, sets[s].seeds.points, threads, row);
    else
      measureTriangles(sets[s].seeds.points, row);
    row.seconds = secondsSince(t0);
    t0 = Clock::now();
  }
  return rows;
}

std::string plot(const std::vector<Row>& rows) {
  wellspaced::Chart angle, ratio;
  angle.title = "smallest angle of interior simplices";
  angle.xLabel = "points n";
  angle.yLabel = "degrees (3D: dihedral; 2D: triangle angle)";
  angle.logX = angle.logY = true;
  ratio.title = "largest radius-edge ratio of interior simplices";
  ratio.xLabel = "points n";
  ratio.yLabel = "circumradius / shortest edge";
  ratio.logX = ratio.logY = true;
  const struct {
    int dimension;
    const char* set;
    const char* color;
  } series[] = {{3, "poisson", "#d62728"},
                {3, "well-spaced", "#1f77b4"},
                {2, "poisson", "#ff9f40"},
                {2, "well-spaced", "#2ca02c"}};
  for (const auto& s : series) {
    const std::string name = std::string(s.set) + " " + std::to_string(s.dimension) + "D";
    wellspaced::ChartSeries a{name, s.color, {}, {}, false, true},
        r = a, p1{name + ", 1st percentile", s.color, {}, {}, false, false, true};
    for (const Row& row : rows)
      if (row.dimension == s.dimension && row.set == s.set) {
        for (auto* series : {&a, &r, &p1}) series->x.push_back(double(row.points));
        a.y.push_back(row.smallestAngle);
        r.y.push_back(row.largestRadiusEdge);
        p1.y.push_back(row.p1Angle);
      }
    if (a.x.empty()) continue;
    angle.series.push_back(a);
    if (s.dimension == 3) angle.series.push_back(p1);  // in 3D the smallest angle is a sliver's
    ratio.series.push_back(r);
  }
  return wellspaced::chartsSvg({angle, ratio}, "Delaunay quality: uniform Poisson points against well-spaced points");
}

}  // namespace

int main(int argc, char** argv) {
  const double maxN = argc > 1 ? std::atof(argv[1]) : 1e6;
  const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
  const std::string svg = argc > 3 ? argv[3] : "bey.svg";
  std::vector<Row> rows;
  std::printf("%3s %8s %9s %-12s %9s %10s %9s %12s %10s %8s\n", "dim", "n", "points", "set", "interior", "min angle",
              "p1 angle", "max rad-edge", "p99 r-e", "seconds");
  for (int dimension : {3, 2})
    for (double n = 1e3; n <= maxN * (1 + 1e-9); n *= 10)
      for (const Row& r : runCount(dimension, n, threads)) {
        rows.push_back(r);
        std::printf("%3d %8.0e %9zu %-12s %9zu %10.4g %9.4g %12.4g %10.4g %8.2f\n", r.dimension, r.target, r.points,
                    r.set.c_str(), r.interior, r.smallestAngle, r.p1Angle, r.largestRadiusEdge, r.p99RadiusEdge,
                    r.seconds);
        std::fflush(stdout);
      }
  std::printf(
      "angles in degrees: 3D the smallest dihedral angle of a tet, 2D the smallest angle of a triangle; "
      "interior: circumball inside the unit cube (square)\n");
  wellspaced::writeFileAtomically(svg, plot(rows));
  std::printf("plot: %s\n", svg.c_str());
  return 0;
}
