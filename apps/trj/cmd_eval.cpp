// trj eval: metrics of checkpoints on a dataset's held-out split.
#include <iostream>

#include "commands.hpp"
#include "trj/config/json_config.hpp"
#include "trj/eval/evaluate.hpp"

namespace trj::cli {

void addEval(CLI::App& app, Runner& run) {
  struct Opts { std::string config, dataset, out; std::vector<std::string> checkpoints, set; bool overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("eval", "L2-V, L2-J, L2-N, jitter and drift of checkpoints on a dataset's test split");
  sub->footer(std::string("Writes <out>/metrics.md, metrics.csv, drift.md, drift.csv and preview/<category>/contact_sheet.png;\n"
                          "prints the tables.\n") + kExitCodes);
  sub->add_option("--config", o->config, "JSON config (configs/eval-demo.json)");
  sub->add_option("--dataset", o->dataset, "dataset folder (overrides the config)");
  sub->add_option("--checkpoint", o->checkpoints, "checkpoint (repeatable; overrides the config's list)");
  sub->add_option("--out", o->out, "output folder");
  sub->add_option("--set", o->set, "override a config key (repeatable)");
  sub->add_flag("--overwrite", o->overwrite, "replace earlier tables and previews in --out (else exit 1)");
  sub->callback([&run, o] {
    run = [o] {
      nlohmann::json j = o->config.empty() ? nlohmann::json::object() : readJsonFile(o->config);
      for (const auto& s : o->set) applyOverride(j, s);
      if (!o->dataset.empty()) j["dataset"] = o->dataset;
      if (!o->checkpoints.empty()) j["checkpoints"] = o->checkpoints;
      if (!o->out.empty()) j["out"] = o->out;
      EvalConfig cfg = parseConfig<EvalConfig>(j, o->config.empty() ? "eval flags" : o->config);
      EvalResult r = evaluate(cfg, true, o->overwrite);
      std::cout << r.markdown;
      return 0;
    };
  });
}

}  // namespace trj::cli
