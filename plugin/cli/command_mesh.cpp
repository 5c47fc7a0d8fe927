// wellspaced mesh SCENE.json [-i SEEDS.{xyz,ply}] -o MESH.{vtu,msh,mesh,node} [--keep RULE]
//                 [--seed N] [--threads N] [--max-points N]
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "commands.h"
#include "terminal_progress.h"
#include "wellspaced/errors.h"
#include "wellspaced/mesh.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced::cli {

namespace {

struct MeshArgs {
  std::string scene, input, output;
  std::string keep = "circumcenter";
  std::optional<std::uint64_t> seed;
  int threads = 0;
  std::uint64_t maxPoints = GenerateOptions{}.maxPoints;
  bool quiet = false;
};

double secondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

int runMesh(const MeshArgs& a) {
  meshFormatFor(a.output);  // refuse a bad output name before any work
  Scene scene = loadScene(a.scene);
  if (scene.dimension != 3) throw InputError(scene.file + ": /dimension: meshes exist for dimension 3 only so far");
  TerminalProgress progress(!a.quiet);
  const auto start = std::chrono::steady_clock::now();
  std::vector<Point3> points;
  if (!a.input.empty()) {
    progress("read", 0);
    points = readSeeds(a.input).points;
  } else {
    GenerateOptions options;
    options.seed = a.seed;
    options.threads = a.threads;
    options.maxPoints = a.maxPoints;
    options.progress = [&](const std::string& phase, double f) { progress(phase, f); };
    points = generate(scene, options).points;
  }
  auto t0 = std::chrono::steady_clock::now();
  progress("delaunay", 0);
  const TetMesh delaunay = delaunayTetrahedralize(points, a.threads);
  const double secondsDelaunay = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  progress("restrict", 0);
  const TetMesh mesh = withoutUnusedVertices(restrictToDomain(
      delaunay, *scene.geometry3.domain, a.keep == "centroid" ? KeepRule::Centroid : KeepRule::Circumcenter));
  const double secondsRestrict = secondsSince(t0);
  t0 = std::chrono::steady_clock::now();
  progress("write", 0);
  writeMesh(mesh, a.output);
  const double secondsWrite = secondsSince(t0);
  progress("write", 1);
  progress.finish();
  if (!a.quiet)
    std::fprintf(stderr,
                 "%s: %zu vertices (%zu seeds in no kept tet left out), %zu tets (of %zu Delaunay tets, %s rule), "
                 "%zu boundary faces in %.2f s (delaunay %.2f s, restrict %.2f s, write %.2f s)\n",
                 a.output.c_str(), mesh.vertices.size(), points.size() - mesh.vertices.size(), mesh.tets.size(),
                 delaunay.tets.size(), a.keep.c_str(),
                 mesh.boundaryFaces.size(), secondsSince(start), secondsDelaunay, secondsRestrict, secondsWrite);
  return 0;
}

}  // namespace

Runner addMeshCommand(CLI::App& app) {
  auto args = std::make_shared<MeshArgs>();
  CLI::App* cmd = app.add_subcommand("mesh", "Delaunay tetrahedralization of the seeds, restricted to the domain");
  cmd->add_option("scene", args->scene, "scene file (wellspaced-scene/1 JSON)")->required();
  cmd->add_option("-i,--input", args->input, "seeds (.xyz or .ply, from any source); default: generate them");
  cmd->add_option("-o,--output", args->output, "output mesh: .vtu, .msh (Gmsh 4.1), .mesh (Medit) or .node (TetGen)")
      ->required();
  cmd->add_option("--keep", args->keep, "keep a tet when its circumcenter (default) or centroid lies in the domain")
      ->check(CLI::IsMember({"circumcenter", "centroid"}));
  cmd->add_option("--seed", args->seed, "random seed when generating (overrides the scene's generator.seed)");
  cmd->add_option("--threads", args->threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-points", args->maxPoints, "refuse scenes that need more points (default 1e8)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary on the terminal");
  return [cmd, args]() { return cmd->parsed() ? runMesh(*args) : -1; };
}

}  // namespace wellspaced::cli
