// The subcommands of the wellspaced tool. Each add*Command registers its options on the app and
// returns the function that runs it once parsed; every subcommand has --quiet. The runner
// returns the exit code (0 success, 1 bad input or failed check); it may throw
// wellspaced::InputError / LimitError, which main turns into exit code 1 with the message.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace wellspaced::cli {

using Runner = std::function<int()>;

Runner addGenerateCommand(CLI::App& app);
Runner addMeshCommand(CLI::App& app);
Runner addCheckCommand(CLI::App& app);
Runner addPoissonCommand(CLI::App& app);
Runner addPlummerCommand(CLI::App& app);
Runner addFieldCommand(CLI::App& app);

}  // namespace wellspaced::cli
