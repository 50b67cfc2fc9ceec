// trj study: an experiment over the cross product of factors and seeds, summarised.
#include <spdlog/spdlog.h>

#include <iostream>

#include "commands.hpp"
#include "trj/config/json_config.hpp"
#include "trj/core/subprocess.hpp"
#include "trj/eval/study.hpp"

namespace trj::cli {

void addStudy(CLI::App& app, Runner& run) {
  struct Opts { std::string config, out; std::vector<std::string> set; bool overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("study", "run an experiment over factors and seeds, summarise by split (mean and spread)");
  sub->footer(std::string("Re-running skips the experiments' finished steps; one whose settings changed is redone only\n"
                          "with --overwrite.\n") + kExitCodes);
  sub->add_option("--config", o->config, "JSON config (configs/studies/residual-per-category.json)")->required();
  sub->add_option("--out", o->out, "study folder (overrides the config's 'out')");
  sub->add_option("--set", o->set, "override a config key (repeatable)");
  sub->add_flag("--overwrite", o->overwrite, "redo an experiment's dataset or training whose settings changed (else exit 1)");
  sub->callback([&run, o] {
    run = [o] {
      const StudyConfig cfg = loadConfig<StudyConfig>(o->config, o->set, o->out);
      StudyResult r = runStudy(cfg, o->config, true, currentExecutable(), o->overwrite);
      std::cout << r.markdown;
      spdlog::info("study done in {:.0f} s; summary in {}/study.md", r.seconds, cfg.out);
      return 0;
    };
  });
}

}  // namespace trj::cli
