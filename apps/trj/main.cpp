// trj: the command-line tool. Parses flags, sets up logging and threads, runs one
// subcommand and turns a trj::Error into one line on stderr and its exit code.
#include <csignal>
#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "trj/core/error.hpp"
#include "trj/core/log.hpp"
#include "trj/core/progress.hpp"
#include "trj/core/threads.hpp"
#include "trj/nn/runtime.hpp"

namespace trj::cli {
const char* const kExitCodes =
    "Exit codes:\n"
    "  0  success\n"
    "  1  usage error (unknown flag, missing or malformed argument; an earlier output\n"
    "     that only --overwrite, or --resume, may replace)\n"
    "  2  bad input (unreadable or invalid file, config key or value)\n"
    "  3  runtime or numerical failure (failed solve, non-finite loss, write error)\n"
    "  130 interrupted\n";
}

int main(int argc, char** argv) {
  using namespace trj;
  CLI::App app{"trj: motion transfer onto unrigged meshes with Temporal Residual Jacobians"};
  app.footer(cli::kExitCodes);
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("trj ") + TRJ_VERSION);
  std::string log_level = "info";
  int threads = 0;
  bool quiet = false;
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  app.add_option("--threads", threads, "worker threads (default: all cores of this machine)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("-q,--quiet", quiet, "no progress output");

  cli::Runner run;
  cli::addInfo(app, run);
  cli::addMakeDataset(app, run);
  cli::addTrain(app, run);
  cli::addRetarget(app, run);
  cli::addEval(app, run);
  cli::addExperiment(app, run);
  cli::addStudy(app, run);
  cli::addMakeMesh(app, run);
  cli::addExportModel(app, run);
  cli::addModels(app, run);
  cli::addRender(app, run);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "trj: usage error: %s (see trj --help)\n", e.what());
    return int(ExitCode::usage);
  }

  try {
    initLogging(log_level);
    Progress::setGloballyEnabled(!quiet);
    installCachingAllocator();
    setThreadCount(threads > 0 ? threads : hardwareThreads());
    return run ? run() : int(ExitCode::ok);
  } catch (const Error& e) {
    std::fprintf(stderr, "trj: error: %s\n", e.what());
    return int(e.code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "trj: error: out of memory\n");
    return int(ExitCode::runtime);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "trj: error: %s\n", e.what());
    return int(ExitCode::runtime);
  }
}
