// The subcommands of the trj binary. Each lives in its own file, registers its
// flags on the CLI11 app and returns the function that runs it. The functions
// return an exit code and may throw trj::Error; main() maps errors to exit codes.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace trj::cli {

using Runner = std::function<int()>;

/// Adds one subcommand; `run` is set to its body when the subcommand is chosen.
void addInfo(CLI::App& app, Runner& run);
void addMakeDataset(CLI::App& app, Runner& run);
void addTrain(CLI::App& app, Runner& run);
void addRender(CLI::App& app, Runner& run);
void addRetarget(CLI::App& app, Runner& run);
void addEval(CLI::App& app, Runner& run);
void addExperiment(CLI::App& app, Runner& run);
void addStudy(CLI::App& app, Runner& run);
void addMakeMesh(CLI::App& app, Runner& run);
void addExportModel(CLI::App& app, Runner& run);
void addModels(CLI::App& app, Runner& run);

/// Text for the exit codes, appended to every --help.
extern const char* const kExitCodes;

}  // namespace trj::cli
