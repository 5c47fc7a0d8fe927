/// @file mesh3_driver.cpp
/// @brief The CGAL Mesh_3 peer of bench/run: meshes a scene's domain with CGAL's Delaunay
///        refinement (TBB-parallel) at sizes proportional to the scene's own spacing g, so the
///        peer sees the same domain and the same spacing as the generator.
///
///   mesh3_driver SCENE.json --size-factor C [-o VERTICES.ply] [--threads N]
///
/// The domain is the implicit function CsgDomain::signedBound (exact sign: the same membership
/// as the generator), its creases (findSharpFeatures) are protected as polyline features, and
/// edge, facet and cell sizes are C * g(x). Mesh_3's defaults otherwise: radius-edge bound 2,
/// facet angle 25 degrees, then its sliver perturber and exuder. Prints one JSON line,
/// {"vertices": ..., "cells": ..., "seconds_refine": ..., "seconds_optimize": ...}: the mesh's
/// vertices (those of its cells), its cells, and the seconds of make_mesh_3's two phases alone.
#define CGAL_CONCURRENT_MESH_3

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Labeled_mesh_domain_3.h>
#include <CGAL/Mesh_complex_3_in_triangulation_3.h>
#include <CGAL/Mesh_criteria_3.h>
#include <CGAL/Mesh_domain_with_polyline_features_3.h>
#include <CGAL/Mesh_triangulation_3.h>
#include <CGAL/make_mesh_3.h>
// After make_mesh_3.h: the exuder needs the concurrent work-sharing types it brings.
#include <CGAL/exude_mesh_3.h>
#include <CGAL/perturb_mesh_3.h>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include "wellspaced/csg/sharp_features.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Domain = CGAL::Mesh_domain_with_polyline_features_3<CGAL::Labeled_mesh_domain_3<Kernel>>;
using Triangulation = CGAL::Mesh_triangulation_3<Domain, CGAL::Default, CGAL::Parallel_tag>::type;
using Complex = CGAL::Mesh_complex_3_in_triangulation_3<Triangulation, Domain::Corner_index, Domain::Curve_index>;
using Criteria = CGAL::Mesh_criteria_3<Triangulation>;
using Polyline = std::vector<Point>;

/// Polyline pieces per full turn of a crease arc: a chord deviates from its arc by
/// r (1 - cos(pi / 256)) < 1e-4 r, far below any mesh size of the bench.
constexpr double kPiecesPerTurn = 256;

/// Mesh_3's surface approximation bound relative to the local size: tight enough that the
/// sphere's facets stay on it; planar faces ignore it.
constexpr double kFacetDistancePerSize = 0.1;

struct DriverArgs {
  std::string scene;
  std::string output;     ///< the mesh's vertices (.ply or .xyz); empty: none written
  double sizeFactor = 1;  ///< Mesh_3's sizes are sizeFactor * g(x) (length units per length unit)
  int threads = 0;        ///< 0: all cores
};

/// A Mesh_3 size field: factor * g(x), g the scene's spacing (scale included).
struct SpacingSize {
  const wellspaced::Scene* scene;
  const wellspaced::Report* prepared;
  double factor;
  double operator()(const Point& p, int, const Domain::Index&) const {
    return factor * wellspaced::spacingAt(*scene, *prepared, {p.x(), p.y(), p.z()});
  }
};

std::vector<Polyline> creasePolylines(const wellspaced::CsgDomain<3>& domain) {
  std::vector<Polyline> polylines;
  for (const wellspaced::CreaseCurve& c : wellspaced::findSharpFeatures(domain).creases) {
    const int pieces = c.kind == wellspaced::CreaseCurve::Kind::Segment
                           ? 1
                           : std::max(8, int(std::ceil(kPiecesPerTurn * std::abs(c.t1 - c.t0) / (2 * M_PI))));
    Polyline line;
    for (int i = 0; i <= pieces; ++i) {
      const wellspaced::Vec<3> x = c.point(c.t0 + (c.t1 - c.t0) * double(i) / pieces);
      line.emplace_back(x[0], x[1], x[2]);
    }
    // A whole circle must end exactly where it starts: Mesh_3 takes it for a cycle then, and not
    // for two corners a rounding error apart.
    if (c.kind == wellspaced::CreaseCurve::Kind::Arc && std::abs(std::abs(c.t1 - c.t0) - 2 * M_PI) < 1e-12)
      line.back() = line.front();
    polylines.push_back(std::move(line));
  }
  return polylines;
}

int runDriver(const DriverArgs& a) {
  if (!(a.sizeFactor > 0) || !std::isfinite(a.sizeFactor)) {
    char given[32];
    std::snprintf(given, sizeof given, "%g", a.sizeFactor);
    throw wellspaced::InputError(std::string("--size-factor: expected a positive number, got ") + given);
  }
  if (!a.output.empty()) wellspaced::seedFormatFor(a.output);  // refuse a bad name before the work
  const int threads = a.threads > 0 ? a.threads : tbb::info::default_concurrency();
  tbb::global_control parallelism(tbb::global_control::max_allowed_parallelism, std::size_t(threads));

  wellspaced::Scene scene = wellspaced::loadScene(a.scene);
  if (scene.dimension != 3)
    throw wellspaced::InputError(a.scene + ": /domain: expected a 3D scene for Mesh_3, got a 2D one");
  wellspaced::GenerateOptions prepareOptions;
  prepareOptions.threads = threads;
  const wellspaced::Report prepared = wellspaced::prepareSpacing(scene, prepareOptions);
  const wellspaced::CsgDomain<3>& csg = *scene.geometry3.domain;

  const auto& box = csg.bounds();
  const Point center((box.lo[0] + box.hi[0]) / 2, (box.lo[1] + box.hi[1]) / 2, (box.lo[2] + box.hi[2]) / 2);
  double radius2 = 0;
  for (int k = 0; k < 3; ++k) radius2 += std::pow(box.hi[k] - box.lo[k], 2) / 4;
  // Mesh_3 asks the sign of the function; signedBound's sign is the exact membership.
  std::function<double(const Point&)> inside = [&csg](const Point& p) {
    return csg.signedBound(wellspaced::Vec<3>{{p.x(), p.y(), p.z()}});
  };
  Domain domain = Domain::create_implicit_mesh_domain(inside, Kernel::Sphere_3(center, radius2 * 1.21),
                                                      CGAL::parameters::relative_error_bound = 1e-6);
  const std::vector<Polyline> creases = creasePolylines(csg);
  domain.add_features(creases.begin(), creases.end());

  const SpacingSize size{&scene, &prepared, a.sizeFactor};
  const SpacingSize distance{&scene, &prepared, a.sizeFactor * kFacetDistancePerSize};
  namespace params = CGAL::parameters;
  const Criteria criteria(params::edge_size = size, params::facet_angle = 25, params::facet_size = size,
                          params::facet_distance = distance, params::cell_radius_edge_ratio = 2,
                          params::cell_size = size);
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  // make_mesh_3's defaults, its two phases timed apart: the refinement places the vertices, then
  // the sliver perturber and exuder improve the tets, each for at most the refinement's time.
  Complex c3t3 = CGAL::make_mesh_3<Complex>(domain, criteria, params::no_perturb(), params::no_exude());
  const auto t1 = Clock::now();
  const double secondsRefine = std::chrono::duration<double>(t1 - t0).count();
  CGAL::perturb_mesh_3(c3t3, domain, params::time_limit = secondsRefine);
  CGAL::exude_mesh_3(c3t3, params::time_limit = secondsRefine);
  const double secondsOptimize = std::chrono::duration<double>(Clock::now() - t1).count();

  std::unordered_set<Triangulation::Vertex_handle> used;
  for (auto c = c3t3.cells_in_complex_begin(); c != c3t3.cells_in_complex_end(); ++c)
    for (int k = 0; k < 4; ++k) used.insert(c->vertex(k));
  if (!a.output.empty()) {
    wellspaced::SeedSet vertices;
    for (const auto& v : used) {
      const Point& p = v->point().point();
      vertices.points.push_back({p.x(), p.y(), p.z()});
      vertices.spacing.push_back(wellspaced::spacingAt(scene, prepared, vertices.points.back()));
    }
    wellspaced::writeSeeds(vertices, a.output);
  }
  std::printf("{\"vertices\": %zu, \"cells\": %zu, \"seconds_refine\": %.6g, \"seconds_optimize\": %.6g}\n",
              used.size(), std::size_t(c3t3.number_of_cells_in_complex()), secondsRefine, secondsOptimize);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  DriverArgs args;
  CLI::App app("CGAL Mesh_3 of a wellspaced scene's domain at sizes proportional to its spacing (bench/run's peer)");
  app.add_option("scene", args.scene, "scene file (wellspaced-scene/1 JSON)")->required();
  app.add_option("--size-factor", args.sizeFactor, "edge, facet and cell sizes are this times g(x) (default 1)");
  app.add_option("-o,--output", args.output, "write the mesh's vertices here (.ply or .xyz)");
  app.add_option("--threads", args.threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  try {
    return runDriver(args);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mesh3_driver: %s\n", e.what());
    return 1;
  }
}
