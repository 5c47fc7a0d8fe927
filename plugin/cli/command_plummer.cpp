// wellspaced plummer --stars N [--scale A | --units virial] [--center X,Y,Z] [--seed S]
//                    [--mass-cutoff M] [--velocities] -o STARS.{ply,xyz}
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "commands.h"
#include "wellspaced/wellspaced.h"

namespace wellspaced::cli {

namespace {

struct PlummerArgs {
  std::uint64_t stars = 0;
  double scale = 1;
  std::string units = "plummer";
  std::string center = "0,0,0";
  std::uint64_t seed = 1;
  double massCutoff = kPlummerDefaultMassCutoff;
  bool velocities = false;
  std::string output;
  bool quiet = false;
};

/// "x,y,z" as a point; false if the text is anything else.
bool parsePoint(const std::string& text, Vec<3>& out) {
  std::istringstream in(text);
  char comma1 = 0, comma2 = 0;
  in >> out[0] >> comma1 >> out[1] >> comma2 >> out[2];
  return in && comma1 == ',' && comma2 == ',' && in.peek() == std::char_traits<char>::eof() &&
         std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2]);
}

int runPlummer(const PlummerArgs& a) {
  seedFormatFor(a.output);  // refuse a bad output name before any work
  PlummerSampling model;
  model.stars = a.stars;
  model.scale = a.units == "virial" ? kPlummerVirialScale : a.scale;
  parsePoint(a.center, model.center);
  model.massCutoff = a.massCutoff;
  model.velocities = a.velocities;
  std::mt19937_64 rng(a.seed);
  const PlummerStars stars = samplePlummer(model, rng);
  writeStars(model, stars, a.output);
  if (!a.quiet) {
    const PlummerSlopeAnalysis one = analyzePlummerSlope(1, double(model.stars), model.scale);
    std::fprintf(stderr,
                 "%s: %llu stars, Plummer radius %.4g (%s units), mass cut-off %.6g (r <= %.4g)%s\n"
                 "  ls'(r) = 1 at r = %.4g; the untruncated model has %.3g stars beyond it on average\n",
                 a.output.c_str(), static_cast<unsigned long long>(model.stars), model.scale, a.units.c_str(),
                 model.massCutoff, stars.cutoffRadius, a.velocities ? ", with velocities" : "", one.radius,
                 one.expectedBeyond);
  }
  return 0;
}

}  // namespace

Runner addPlummerCommand(CLI::App& app) {
  auto args = std::make_shared<PlummerArgs>();
  CLI::App* cmd = app.add_subcommand("plummer", "draw the stars of a Plummer star cluster (Aarseth-Henon-Wielen)");
  cmd->add_option("--stars", args->stars, "number of stars N")->required()->check(CLI::PositiveNumber);
  CLI::Option* scale = cmd->add_option("--scale", args->scale, "Plummer radius a (default 1)")->check(CLI::PositiveNumber);
  cmd->add_option("--units", args->units,
                  "plummer: G = M = 1 and Plummer radius a (velocities scale by a^(-1/2)); virial: Henon units, "
                  "a = 3 pi / 16 (total energy -1/4)")
      ->check(CLI::IsMember({"plummer", "virial"}))
      ->excludes(scale);
  cmd->add_option("--center", args->center, "cluster center x,y,z (default 0,0,0)")
      ->check(CLI::Validator(
          [](std::string& s) {
            Vec<3> p;
            return parsePoint(s, p) ? std::string() : "expected three finite numbers x,y,z, got " + s;
          },
          "X,Y,Z"));
  cmd->add_option("--seed", args->seed, "random seed (default 1): the same seed gives the same file");
  cmd->add_option("--mass-cutoff", args->massCutoff,
                  "enclosed-mass fraction m in (0, 1] the radii are drawn from (default 0.999: r <= 38.7 a; 1: none)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--velocities", args->velocities, "also draw velocities (vx, vy, vz in the output)");
  cmd->add_option("-o,--output", args->output, "output stars: .ply (x, y, z, spacing[, vx, vy, vz]) or .xyz")
      ->required();
  cmd->add_flag("-q,--quiet", args->quiet, "no summary on the terminal");
  return [cmd, args]() { return cmd->parsed() ? runPlummer(*args) : -1; };
}

}  // namespace wellspaced::cli
