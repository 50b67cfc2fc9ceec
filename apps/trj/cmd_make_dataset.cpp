// trj make-dataset: write a dataset from the built-in body or from SMPL-H + AMASS.
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "trj/config/json_config.hpp"
#include "trj/data/make_dataset.hpp"

namespace trj::cli {

void addMakeDataset(CLI::App& app, Runner& run) {
  struct Opts { std::string config, out; std::vector<std::string> set; bool overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("make-dataset", "write a training dataset (built-in body and motions, or SMPL-H + AMASS)");
  sub->footer(kExitCodes);
  sub->add_option("--config", o->config, "JSON config (e.g. configs/dataset-demo.json)")->required();
  sub->add_option("--out", o->out, "dataset folder (overrides the config's 'out')");
  sub->add_option("--set", o->set, "override a config key: --set builtin.frames=64 (repeatable)");
  sub->add_flag("--overwrite", o->overwrite, "replace a dataset already in the folder");
  sub->callback([&run, o] {
    run = [o] {
      const MakeDatasetConfig cfg = loadConfig<MakeDatasetConfig>(o->config, o->set, o->out);
      MakeDatasetResult r = makeDataset(cfg, o->overwrite);
      spdlog::info("wrote {} sequences ({} frames) in {:.1f} s: {}", r.sequences, r.frames, r.seconds, r.manifest);
      return 0;
    };
  });
}

}  // namespace trj::cli
