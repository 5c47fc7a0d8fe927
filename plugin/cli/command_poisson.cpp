// wellspaced poisson SCENE.json (-n N | --match SEEDS.{xyz,ply}) -o OUT.{xyz,ply} [--seed N]
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "commands.h"
#include "terminal_progress.h"
#include "wellspaced/poisson.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced::cli {

namespace {

struct PoissonArgs {
  std::string scene, match, output;
  std::uint64_t count = 0;
  std::optional<std::uint64_t> seed;
  bool quiet = false;
};

int runPoisson(const PoissonArgs& a) {
  seedFormatFor(a.output);  // refuse a bad output name before any work
  Scene scene = loadScene(a.scene);
  const std::uint64_t count = a.match.empty() ? a.count : readSeeds(a.match).points.size();
  TerminalProgress progress(!a.quiet);
  const auto t0 = std::chrono::steady_clock::now();
  GenerateOptions options;
  options.progress = [&](const std::string& phase, double f) { progress(phase, f); };
  const Report prepared = prepareSpacing(scene, options);
  progress("poisson", 0);
  const SeedSet points = poissonSample(scene, prepared, count, a.seed ? *a.seed : scene.generator.seed);
  progress("write", 0);
  writeSeeds(points, a.output);
  progress("write", 1);
  progress.finish();
  if (!a.quiet)
    std::fprintf(stderr, "%s: %zu uniform Poisson points in %.2f s\n", a.output.c_str(), points.points.size(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return 0;
}

}  // namespace

Runner addPoissonCommand(CLI::App& app) {
  auto args = std::make_shared<PoissonArgs>();
  CLI::App* cmd = app.add_subcommand("poisson", "uniform Poisson points in the domain: the baseline");
  cmd->add_option("scene", args->scene, "scene file (wellspaced-scene/1 JSON)")->required();
  CLI::Option* count = cmd->add_option("-n,--count", args->count, "number of points")->check(CLI::NonNegativeNumber);
  CLI::Option* match =
      cmd->add_option("--match", args->match, "take the number of points from this seed set (.xyz or .ply)");
  count->excludes(match);
  cmd->add_option("-o,--output", args->output, "output points: .xyz or .ply (with g at each point)")->required();
  cmd->add_option("--seed", args->seed, "random seed (default: the scene's generator.seed)");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary on the terminal");
  cmd->callback([count, match] {
    if (count->count() + match->count() != 1) throw CLI::RequiredError("exactly one of -n and --match");
  });
  return [cmd, args]() { return cmd->parsed() ? runPoisson(*args) : -1; };
}

}  // namespace wellspaced::cli
