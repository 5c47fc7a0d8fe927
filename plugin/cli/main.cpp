// wellspaced: the command-line tool. Exit codes: 0 success, 1 bad input, refused work or a
// failed check (the message names the file), 2 usage.
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

int main(int argc, char** argv) {
  CLI::App app{"wellspaced: well-spaced point sets from a CSG domain and a spacing formula"};
  app.set_version_flag("--version", std::string("wellspaced ") + wellspaced::kVersion);
  app.require_subcommand(1);
  // Each runner returns -1 when its subcommand was not the one given.
  const std::vector<wellspaced::cli::Runner> commands = {
      wellspaced::cli::addGenerateCommand(app),
      wellspaced::cli::addMeshCommand(app),
      wellspaced::cli::addCheckCommand(app),
      wellspaced::cli::addPoissonCommand(app),
      wellspaced::cli::addPlummerCommand(app),
      wellspaced::cli::addFieldCommand(app),
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    for (const auto& run : commands)
      if (const int code = run(); code >= 0) return code;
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
