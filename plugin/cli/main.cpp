// wellspaced: the command-line tool. Exit codes: 0 success, 1 bad input, refused work or a
// failed check (the message names the file), 2 usage.
#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "commands.h"
#include "wellspaced/errors.h"
#include "wellspaced/wellspaced.h"

int main(int argc, char** argv) {
  // Freed memory stays with the process for the next allocation instead of going back to the
  // system: a fresh page costs a fault (several microseconds on a virtual machine), and the
  // pipeline's phases free and allocate tens of megabytes each. Blocks up to 32 MiB (glibc's
  // largest threshold) come from the heap, which is trimmed only when 1 GiB at its top is free.
  // Measured on the 10^6 cube: 5800 -> 2500 page faults, 0.36 -> 0.30 s; peak RSS 67 -> 78 MiB.
  // The heaps grow 64 MiB beyond each request: far fewer brk and mprotect calls, each costly on
  // a virtual machine (graded scene with sizes halved, 3 runs taking turns: 1.44-1.49 ->
  // 1.39-1.42 s, system time 0.11-0.16 -> 0.05-0.11 s; the cubes unchanged; peak RSS at the
  // 10^7 cube 501 -> 534 MiB, untouched padding is not resident but fragments the heaps).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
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
      if (const int code = run(); code >= 0) {
        // The command's files are committed and its objects gone: what exit would still do is
        // run the static destructors (OpenVDB's module's, TBB's, which joins its workers), none
        // of which leaves anything the system does not reclaim (measured: 1.3 ms of a run that
        // loads OpenVDB).
        std::fflush(nullptr);
        std::_Exit(code);
      }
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
