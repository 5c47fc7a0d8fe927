// wellspaced: the command-line tool. Exit codes: 0 success, 1 bad input or refused work (the
// message names the file), 2 usage.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace {

/// One line per phase on a terminal, its percentage updated in place.
class TerminalProgress {
 public:
  explicit TerminalProgress(bool enabled) : enabled_(enabled && ::isatty(STDERR_FILENO)) {}
  ~TerminalProgress() { finish(); }

  void operator()(const std::string& phase, double fraction) {
    if (!enabled_) return;
    if (phase != phase_) {
      finish();
      phase_ = phase;
      start_ = std::chrono::steady_clock::now();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::fprintf(stderr, "\r%-10s %5.1f%%  %7.2f s", phase.c_str(), 100 * fraction, seconds);
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && !phase_.empty()) std::fputc('\n', stderr);
    phase_.clear();
  }

 private:
  bool enabled_;
  std::string phase_;
  std::chrono::steady_clock::time_point start_;
};

int runGenerate(const std::string& scenePath, const std::string& output, const std::string& reportPath,
                const std::optional<std::uint64_t>& seed, int threads, std::uint64_t maxPoints, bool quiet) {
  using namespace wellspaced;
  seedFormatFor(output);  // refuse a bad output name before any work
  Scene scene = loadScene(scenePath);
  TerminalProgress progress(!quiet);
  GenerateOptions options;
  options.seed = seed;
  options.threads = threads;
  options.maxPoints = maxPoints;
  options.progress = [&](const std::string& phase, double f) { progress(phase, f); };
  SeedSet seeds = generate(scene, options);
  progress("write", 0);
  const auto t0 = std::chrono::steady_clock::now();
  writeSeeds(seeds, output);
  seeds.report.secondsWrite = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  seeds.report.secondsTotal += seeds.report.secondsWrite;
  progress("write", 1);
  progress.finish();
  if (!reportPath.empty()) writeFileAtomically(reportPath, reportToJson(seeds.report));
  if (!quiet) {
    const Report& r = seeds.report;
    std::fprintf(stderr, "%s: %llu points (alpha %.4g, scale %.4g, delta %.4g) in %.2f s\n", output.c_str(),
                 static_cast<unsigned long long>(r.points), r.lipschitz, r.scale, r.delta, r.secondsTotal);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"wellspaced: well-spaced point sets from a CSG domain and a spacing formula"};
  app.set_version_flag("--version", std::string("wellspaced ") + wellspaced::kVersion);
  app.require_subcommand(1);

  std::string scenePath, output, reportPath;
  std::optional<std::uint64_t> seed;
  int threads = 0;
  std::uint64_t maxPoints = wellspaced::GenerateOptions{}.maxPoints;
  bool quiet = false;
  CLI::App* gen = app.add_subcommand("generate", "generate a well-spaced seed set from a scene");
  gen->add_option("scene", scenePath, "scene file (wellspaced-scene/1 JSON)")->required();
  gen->add_option("-o,--output", output, "output seeds: .xyz or .ply")->required();
  gen->add_option("--report", reportPath, "write the report (JSON) here");
  gen->add_option("--seed", seed, "random seed (overrides the scene's generator.seed)");
  gen->add_option("--threads", threads, "worker threads (default: all cores)")->check(CLI::NonNegativeNumber);
  gen->add_option("--max-points", maxPoints, "refuse scenes that need more points (default 1e8)")
      ->check(CLI::PositiveNumber);
  gen->add_flag("-q,--quiet", quiet, "no progress or summary on the terminal");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (gen->parsed()) return runGenerate(scenePath, output, reportPath, seed, threads, maxPoints, quiet);
  } catch (const wellspaced::InputError& e) {
    std::fprintf(stderr, "wellspaced: error: %s\n", e.what());
    return 1;
  } catch (const wellspaced::LimitError& e) {
    std::fprintf(stderr, "wellspaced: refused: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "wellspaced: error: %s\n", e.what());
    return 1;
  }
  return 2;
}
