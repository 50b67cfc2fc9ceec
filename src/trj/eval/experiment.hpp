// `trj experiment`: the whole study as one command. Makes the dataset, trains
// every method (on every category when per_category, as the paper's Table 1 does),
// evaluates them and writes the combined table. Each step records what it did in
// <out>; re-running skips the steps that finished with the same settings, resumes
// an interrupted training, and redoes a step whose settings changed.
//
// <out>/data/                  the dataset (trj make-dataset)
// <out>/<train config name>[-<category>]/   one run folder per method (trj train)
// <out>/results/               metrics.md, metrics.csv, drift.*, preview/ (trj eval) on the
//                              test split; <group>/eval.done.json: an evaluation's
//                              settings and results (re-running reads them back)
// <out>/results-<split>/       the same on another split of eval_splits (train, val)
// <out>/jobs/<run>.log         with jobs > 1: each training's own output (its
//                              config.json and result.json beside it)
#pragma once

#include <map>
#include <string>
#include <vector>

#include "trj/config/json_config.hpp"
#include "trj/eval/evaluate.hpp"

namespace trj {

struct ExperimentConfig {
  std::string out = "runs/experiment";
  std::string dataset_config;               ///< a make-dataset config file (its "out" is replaced)
  std::vector<std::string> dataset_set;     ///< --set style overrides of the dataset config
  std::vector<std::string> train_configs;   ///< one train config file per method
  std::vector<std::string> names;           ///< table row names, one per train config; empty: by method
  std::vector<std::string> train_set;       ///< overrides applied to every train config
  /// Multiplies every train config's max_steps (a study's budget: 4 trains each
  /// run four times as many steps, keeping their proportions). 1: as written.
  double step_scale = 1;
  bool per_category = false;                ///< one model per method and category
  /// Warm starts, each "run=source" with both named by their train config's file
  /// stem: the run's model starts from the source run's best checkpoint of the same
  /// group (category), which is trained first (train.init_from, release: TRJ's
  /// posing network starts from a trained NJF(M_t)).
  std::vector<std::string> warm_start;
  std::vector<std::string> categories;      ///< empty: every category of the dataset
  /// The splits evaluated, in order: "test" (held-out bodies, reported) and, for
  /// a study, "train" (the bodies it trained on) and "val" (held-out bodies for
  /// choosing settings).
  std::vector<std::string> eval_splits = {"test"};
  bool preview = true;
  /// Trainings run at once, each in its own trj process with (this process's
  /// threads / jobs) threads, rounded down, at least 1. Runs that warm-start wait
  /// for their source. 1: one after another, in this process. On 2 cores, two
  /// one-thread trainings of the demo's size do about 1.1 times the work of one
  /// two-thread training.
  /// A run's numbers depend on its thread count: the same config at jobs 2 on 2
  /// threads gives what jobs 1 on 1 thread gives.
  int jobs = 1;
  void visit(ConfigVisitor& v);
};

struct ExperimentResult {
  EvalResult eval;  ///< the first of eval_splits
  /// Every split of eval_splits: its rows (method x category), as in eval.results.
  std::map<std::string, std::vector<MethodResult>> bySplit;
  std::vector<std::string> checkpoints;
  std::vector<std::string> skipped;   ///< steps skipped because they were done
  double seconds = 0;
};

/// The warm starts of `config` as run -> source (config stems). Throws InputError
/// naming `origin` for a malformed entry, an unknown name, two configs with one
/// stem, a run with two sources or a cycle.
std::map<std::string, std::string> warmStartSources(const ExperimentConfig& config, const std::string& origin);

/// Runs or resumes the experiment. Relative paths inside `config` are relative to
/// the current directory. Throws what make-dataset, train and eval throw; with
/// jobs > 1, a failed training's error line and exit code, naming its log.
/// `trjExecutable` is the trj binary that runs trainings when jobs > 1 (the CLI
/// passes its own); empty: trainings run in this process whatever jobs says.
/// A dataset or training that finished (or started) with other settings is made
/// again only with `overwrite`; otherwise OutputExists (exit 1) names its folder
/// before it is touched. Evaluation tables always follow the runs (they are derived).
ExperimentResult runExperiment(const ExperimentConfig& config, const std::string& origin, bool progress = true,
                               const std::string& trjExecutable = "", bool overwrite = false);

}  // namespace trj
