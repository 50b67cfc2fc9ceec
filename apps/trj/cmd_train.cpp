// trj train: train TRJ or a baseline from a JSON config.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "commands.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/train/trainer.hpp"

namespace trj::cli {

void addTrain(CLI::App& app, Runner& run) {
  struct Opts { std::string config, out, result; std::vector<std::string> set; bool resume = false, overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("train", "train TRJ, NJF(M_t) or VertexODE on a dataset");
  sub->footer(kExitCodes);
  sub->add_option("--config", o->config, "JSON config (e.g. configs/demo.json)")->required();
  sub->add_option("--out", o->out, "run folder (default: runs/<config name>)");
  sub->add_option("--set", o->set, "override a config key: --set optim.lr=3e-4 (repeatable)");
  sub->add_flag("--resume", o->resume, "continue the run in --out from its latest checkpoint");
  sub->add_flag("--overwrite", o->overwrite, "replace an existing run in --out");
  sub->add_option("--result", o->result, "also write the run's summary as JSON (steps, epochs, seconds, losses)");
  sub->callback([&run, o] {
    run = [o] {
      TrainConfig cfg = loadTrainConfig(o->config, o->set);
      TrainOptions opts;
      opts.runDir = o->out.empty() ? "runs/" + std::filesystem::path(o->config).stem().string() : o->out;
      opts.resume = o->resume;
      opts.overwrite = o->overwrite;
      TrainResult r = train(cfg, opts);
      spdlog::info("{} steps, {} epochs in {:.1f} s; mean vertex loss first epoch {:.4g}, last {:.4g}{}; run folder {}",
                   r.steps, r.epochs, r.seconds, r.firstEpochVertexLoss, r.lastEpochVertexLoss,
                   r.earlyStopped ? " (early stop)" : "", r.runDir);
      if (!o->result.empty()) writeFileAtomic(o->result, trainResultToJson(r).dump(2) + "\n");
      if (r.interrupted) {
        spdlog::warn("interrupted: checkpoint written; continue with --resume --out {}", r.runDir);
        return int(ExitCode::interrupted);
      }
      return 0;
    };
  });
}

}  // namespace trj::cli
