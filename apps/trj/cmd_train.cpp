// trj train: train TRJ or a baseline from a JSON config.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "commands.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/dist/local_launch.hpp"
#include "trj/nn/runtime.hpp"
#include "trj/train/trainer.hpp"

namespace trj::cli {

void addTrain(CLI::App& app, Runner& run) {
  struct Opts {
    std::string config, out, result;
    std::vector<std::string> set;
    bool resume = false, overwrite = false;
    int nproc = 1;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("train", "train TRJ, NJF(M_t) or VertexODE on a dataset");
  sub->footer(kExitCodes);
  sub->add_option("--config", o->config, "JSON config (e.g. configs/demo.json)")->required();
  sub->add_option("--out", o->out, "run folder (default: runs/<config name>)");
  sub->add_option("--set", o->set, "override a config key: --set optim.lr=3e-4 (repeatable)");
  sub->add_flag("--resume", o->resume, "continue the run in --out from its latest checkpoint");
  sub->add_flag("--overwrite", o->overwrite, "replace an existing run in --out");
  sub->add_option("--result", o->result, "also write the run's summary as JSON (steps, epochs, seconds, losses)");
  sub->add_option("--nproc", o->nproc,
                  "train as a data-parallel job of N local processes (ranks; the threads are divided between "
                  "them; batch_sequences must be at least N). Without it, WORLD_SIZE, RANK, MASTER_ADDR and "
                  "MASTER_PORT (torchrun's) make this process one rank of a job")
      ->check(CLI::Range(1, 256));
  sub->callback([&run, o] {
    run = [o] {
      TrainConfig cfg = loadTrainConfig(o->config, o->set);
      TrainOptions opts;
      opts.runDir = o->out.empty() ? "runs/" + std::filesystem::path(o->config).stem().string() : o->out;
      opts.resume = o->resume;
      opts.overwrite = o->overwrite;
      TrainResult r;
      if (o->nproc > 1) {
        const int threads = std::max(1, threadCount() / o->nproc);
        LocalJob job = startLocalRanks(o->nproc, threads, (std::filesystem::path(opts.runDir) / "ranks").string());
        setThreadCount(threads);
        opts.dist = job.env;
        try {
          r = train(cfg, opts);
        } catch (const RuntimeFailure& e) {
          // A child's own error says more than rank 0's "another rank stopped".
          const std::string child = stopLocalRanks(job);
          if (child.empty()) throw;
          throw RuntimeFailure(std::string(e.what()) + "; " + child);
        } catch (...) {
          stopLocalRanks(job);
          throw;
        }
        if (const std::string failed = waitLocalRanks(job, r.interrupted); !failed.empty()) throw RuntimeFailure(failed);
      } else {
        opts.dist = distEnvFromEnvironment();
        r = train(cfg, opts);
      }
      spdlog::info("{} steps, {} epochs in {:.1f} s; {}{}; run folder {}", r.steps, r.epochs, r.seconds,
                   describeVertexLoss(r), r.earlyStopped ? " (early stop)" : "", r.runDir);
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
