// trj experiment: dataset, training of every method, evaluation, one table.
#include <spdlog/spdlog.h>

#include <iostream>

#include "commands.hpp"
#include "trj/config/json_config.hpp"
#include "trj/core/subprocess.hpp"
#include "trj/eval/experiment.hpp"

namespace trj::cli {

void addExperiment(CLI::App& app, Runner& run) {
  struct Opts { std::string config, out; std::vector<std::string> set; bool overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("experiment", "make the data, train every method, evaluate, write the combined table");
  sub->footer(std::string("Re-running skips finished steps and resumes an interrupted training; a dataset or training\n"
                          "whose settings changed is redone only with --overwrite. The tables follow the runs.\n") + kExitCodes);
  sub->add_option("--config", o->config, "JSON config (configs/experiments/demo.json)")->required();
  sub->add_option("--out", o->out, "experiment folder (overrides the config's 'out')");
  sub->add_option("--set", o->set, "override a config key (repeatable)");
  sub->add_flag("--overwrite", o->overwrite, "redo a dataset or training whose settings changed (else exit 1)");
  sub->callback([&run, o] {
    run = [o] {
      const ExperimentConfig cfg = loadConfig<ExperimentConfig>(o->config, o->set, o->out);
      ExperimentResult r = runExperiment(cfg, o->config, true, currentExecutable(), o->overwrite);
      std::cout << r.eval.markdown;
      spdlog::info("experiment done in {:.0f} s; tables in {}/results", r.seconds, cfg.out);
      return 0;
    };
  });
}

}  // namespace trj::cli
