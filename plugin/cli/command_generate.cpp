// wellspaced generate SCENE.json -o OUT.{xyz,ply} [--stream] [--report R.json] [--seed N] [--threads N]
//                     [--gap-filling MODE]
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "terminal_progress.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced::cli {

namespace {

struct GenerateArgs {
  std::string scene, output, report;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> gapFilling;
  int threads = 0;
  std::uint64_t maxPoints = GenerateOptions{}.maxPoints;
  bool quiet = false;
  bool stream = false;
};

std::vector<std::string> gapFillingNames() {
  std::vector<std::string> names;
  for (const auto& [mode, name] : kGapFillingNames) names.push_back(name);
  return names;
}

int runGenerate(const GenerateArgs& a) {
  seedFormatFor(a.output);  // refuse a bad output name before any work
  Scene scene = loadScene(a.scene);
  // The option's check admits the names only.
  if (a.gapFilling) scene.generator.gapFilling = *gapFillingNamed(*a.gapFilling);
  TerminalProgress progress(!a.quiet);
  GenerateOptions options;
  options.seed = a.seed;
  options.threads = a.threads;
  options.maxPoints = a.maxPoints;
  options.progress = [&](const std::string& phase, double f) { progress(phase, f); };
  const Report r =
      generateToFile(scene, options, a.output, a.stream ? FileGeneration::Streamed : FileGeneration::InMemory);
  progress.finish();
  if (!a.report.empty()) writeFileAtomically(a.report, reportToJson(r));
  if (!a.quiet) {
    std::fprintf(stderr, "%s: %llu points (alpha %.4g, scale %.4g, delta %.4g) in %.2f s\n", a.output.c_str(),
                 static_cast<unsigned long long>(r.points), r.lipschitz, r.scale, r.delta, r.secondsTotal);
  }
  return 0;
}

}  // namespace

Runner addGenerateCommand(CLI::App& app) {
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* cmd = app.add_subcommand("generate", "generate a well-spaced seed set from a scene");
  cmd->add_option("scene", args->scene, "scene file (wellspaced-scene/1 JSON)")->required();
  cmd->add_option("-o,--output", args->output, "output seeds: .xyz or .ply")->required();
  cmd->add_option("--report", args->report, "write the report (JSON) here");
  cmd->add_option("--seed", args->seed, "random seed (overrides the scene's generator.seed)");
  cmd->add_option("--gap-filling", args->gapFilling,
                  "two_blockers (the default), one_blocker (faster, worse radius-edge ratios) or off "
                  "(overrides the scene's generator.gap_filling)")
      ->check(CLI::IsMember(gapFillingNames()));
  cmd->add_option("--threads", args->threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--max-points", args->maxPoints, "refuse scenes that need more points (default 1e8)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--stream", args->stream,
                "write the seeds block by block as they are made (Morton order of the octree's blocks), "
                "with memory bounded by a few blocks instead of the whole set; the same file, byte for byte");
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary on the terminal");
  return [cmd, args]() { return cmd->parsed() ? runGenerate(*args) : -1; };
}

}  // namespace wellspaced::cli
