// wellspaced check SCENE.json SEEDS.{xyz,ply} [--json] [--plot QUALITY.svg] [--probes N]
//                  [--coverage interior|everywhere] [--threads N]
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "terminal_progress.h"
#include "wellspaced/certificate.h"
#include "wellspaced/poisson.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced::cli {

namespace {

struct CheckArgs {
  std::string scene, seeds, plot;
  std::string coverage = "everywhere";
  std::uint64_t probes = 0;
  int threads = 0;
  bool json = false;
  bool quiet = false;
};

int runCheck(const CheckArgs& a) {
  Scene scene = loadScene(a.scene);
  const SeedSet seeds = readSeeds(a.seeds);
  TerminalProgress progress(!a.quiet);
  GenerateOptions prepare;
  prepare.threads = a.threads;
  prepare.progress = [&](const std::string& phase, double f) { progress(phase, f); };
  const Report prepared = prepareSpacing(scene, prepare);
  CertificateOptions options;
  options.probes = a.probes;
  options.coverage = a.coverage == "everywhere" ? CoverageRegion::Everywhere : CoverageRegion::Interior;
  options.threads = a.threads;
  options.progress = prepare.progress;
  const Certificate c = certify(scene, prepared, seeds.points, options, seeds.featureDimension);
  if (!a.plot.empty()) {
    progress("baseline", 0);
    const SeedSet poisson = poissonSample(scene, prepared, seeds.points.size(), scene.generator.seed);
    const DelaunayQuality baseline = delaunayQuality(delaunayTetrahedralize(poisson.points, a.threads),
                                                     *scene.geometry3.domain, options.sliverDegrees);
    writeFileAtomically(a.plot, qualityPlotSvg(c, baseline, a.seeds + " against Poisson points of the same count"));
    progress("baseline", 1);
  }
  progress.finish();
  if (a.json)
    std::fputs(certificateToJson(c).c_str(), stdout);
  else if (!a.quiet)
    std::fputs(certificateToText(c, a.seeds).c_str(), stdout);
  if (c.passed) return 0;
  std::fprintf(stderr, "wellspaced: check failed: %s: %s\n", a.seeds.c_str(), certificateFailures(c).c_str());
  return 1;
}

}  // namespace

Runner addCheckCommand(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd =
      app.add_subcommand("check", "certify a seed set from any source: spacing, coverage, Delaunay quality");
  cmd->add_option("scene", args->scene, "scene file (wellspaced-scene/1 JSON)")->required();
  cmd->add_option("seeds", args->seeds, "seeds: .xyz or .ply")->required();
  cmd->add_flag("--json", args->json, "print the certificate as JSON instead of text");
  cmd->add_option("--plot", args->plot, "draw the quality histograms against Poisson points of the same count (SVG)");
  cmd->add_option("--probes", args->probes, "coverage probes (default: max(1e5, 2 x points))")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--coverage", args->coverage,
                  "where coverage is measured: everywhere (default) or interior (>= 2.5 g from the boundary, for seeds "
                  "made without a boundary pass)")
      ->check(CLI::IsMember({"interior", "everywhere"}));
  cmd->add_option("--threads", args->threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "no progress and no text certificate (the exit code tells)");
  return [cmd, args]() { return cmd->parsed() ? runCheck(*args) : -1; };
}

}  // namespace wellspaced::cli
