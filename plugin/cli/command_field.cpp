// wellspaced field SCENE.json --analyze
// wellspaced field SCENE.json --slice z=0.5 -o FIELD.{png,svg} [--resolution N]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "commands.h"
#include "terminal_progress.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced::cli {

namespace {

struct FieldArgs {
  std::string scene, slice, output;
  int resolution = 0;
  bool analyze = false, quiet = false;
};

std::string point(const std::array<double, 3>& p, int dimension) {
  char buf[120];
  if (dimension == 3)
    std::snprintf(buf, sizeof buf, "[%.6g, %.6g, %.6g]", p[0], p[1], p[2]);
  else
    std::snprintf(buf, sizeof buf, "[%.6g, %.6g]", p[0], p[1]);
  return buf;
}

/// One line pair per target slope of the term (factor * ls' = slope).
void printSlope(const char* name, double slope, const PlummerSlopeAnalysis& s) {
  std::printf("  slope %s = %.4g at r_%s = %.6g (asymptotic a (s/K)^(3/2) sqrt(N): %.6g)\n", name, slope, name, s.radius,
              s.radiusAsymptotic);
  std::printf("    expected stars beyond r_%s: N (1 - M(r/a)) = %.6g (N -> infinity: (3/2) (K/s)^3 = %.6g); "
              "P(none beyond) = %.3g\n",
              name, s.expectedBeyond, s.expectedBeyondAsymptotic, s.probabilityNoneBeyond);
}

/// The formula, alpha and what the generator does about it, and the analysis of every plummer term.
void printAnalysis(const Scene& scene, const Report& r) {
  std::printf("scene: %s (dimension %d)\n", scene.file.c_str(), scene.dimension);
  std::printf("formula: %s\n", r.formula.c_str());
  std::printf("alpha over the domain's box: %.6g (%s)\n", r.lipschitz, r.lipschitzMethod.c_str());
  if (r.scale == 1)
    std::printf("beta %.4g: alpha < beta, g = spacing (delta %.6g)\n", r.beta, r.delta);
  else
    std::printf("beta %.4g: alpha >= beta, g = (beta/alpha) spacing, scale %.6g (delta %.6g)\n", r.beta, r.scale,
                r.delta);
  for (std::size_t i = 0; i < scene.plummerTerms.size(); ++i) {
    const PlummerTerm& t = scene.plummerTerms[i];
    const PlummerTermReport& done = r.plummer[i];
    const std::string factor = t.factor == 1 ? "" : ", times the scale factor " + std::to_string(t.factor);
    std::printf("plummer %s: center %s, N %.6g, a %.6g%s\n", t.path.c_str(), point(t.center, scene.dimension).c_str(),
                t.stars, t.scale, factor.c_str());
    std::printf("  ls(center) = %.6g; K = (5/3)(4 pi/3)^(1/3) = %.6g\n", t.factor * plummerSpacing(0, t.stars, t.scale),
                plummerSlopeConstant());
    // The term is factor * ls: its slope is s where ls' = s / factor.
    printSlope("1", 1, analyzePlummerSlope(1 / t.factor, t.stars, t.scale));
    printSlope("beta", r.beta, analyzePlummerSlope(r.beta / t.factor, t.stars, t.scale));
    std::printf("  domain: %s: %s\n", done.action.c_str(), done.summary.c_str());
  }
}

/// "z=0.5" as an axis and a coordinate. @throw InputError
SliceOptions parseSlice(const std::string& text, int resolution) {
  const std::string axes = "xyz";
  const InputError bad("--slice: expected AXIS=VALUE with AXIS x, y or z, e.g. z=0.5, got \"" + text + "\"");
  if (text.size() < 3 || text[1] != '=' || axes.find(text[0]) == std::string::npos) throw bad;
  SliceOptions o;
  o.resolution = resolution;
  o.axis = int(axes.find(text[0]));
  char* end = nullptr;
  o.at = std::strtod(text.c_str() + 2, &end);
  if (end != text.c_str() + text.size() || !std::isfinite(o.at)) throw bad;
  return o;
}

int runField(const FieldArgs& a) {
  if (!a.analyze && a.output.empty()) throw InputError("field: nothing to do: give --analyze, or --slice and -o");
  const SliceOptions slice = parseSlice(a.slice.empty() ? "z=0" : a.slice, a.resolution);
  Scene scene = loadScene(a.scene);
  if (!a.output.empty() && a.slice.empty() && scene.dimension == 3)
    throw InputError(a.scene + ": a 3D scene needs --slice AXIS=VALUE to picture its spacing");
  TerminalProgress progress(!a.quiet);
  GenerateOptions options;
  options.progress = [&](const std::string& phase, double f) { progress(phase, f); };
  const Report prepared = prepareSpacing(scene, options);
  progress.finish();
  if (a.analyze) printAnalysis(scene, prepared);
  if (!a.output.empty()) {
    writeSpacingSlice(scene, slice, a.output);
    if (!a.quiet) std::fprintf(stderr, "%s: the spacing on %s\n", a.output.c_str(), a.slice.empty() ? "the plane" : a.slice.c_str());
  }
  return 0;
}

}  // namespace

Runner addFieldCommand(CLI::App& app) {
  auto args = std::make_shared<FieldArgs>();
  CLI::App* cmd = app.add_subcommand("field", "analyse a scene's spacing formula or picture it on a plane");
  cmd->add_option("scene", args->scene, "scene file (wellspaced-scene/1 JSON)")->required();
  cmd->add_flag("--analyze", args->analyze,
                "print the formula, alpha, and for each plummer term the radii where ls' = 1 and ls' = beta and the "
                "expected number of stars beyond them");
  CLI::Option* slice = cmd->add_option("--slice", args->slice, "the plane AXIS=VALUE, e.g. z=0.5 (2D scenes: omit)");
  CLI::Option* output = cmd->add_option("-o,--output", args->output, "picture of the spacing on the plane: .png or .svg");
  slice->needs(output);
  cmd->add_option("--resolution", args->resolution, "pixels along the picture's longer side (default 512 png, 160 svg)")
      ->check(CLI::Range(8, 8192))
      ->needs(output);
  cmd->add_flag("-q,--quiet", args->quiet, "no progress or summary on the terminal");
  return [cmd, args]() { return cmd->parsed() ? runField(*args) : -1; };
}

}  // namespace wellspaced::cli
