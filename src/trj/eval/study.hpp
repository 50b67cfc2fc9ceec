// `trj study`: one experiment (configs/experiments/*.json) run over the cross
// product of a study's factors and over training seeds, each cell summarised over
// its seeds (mean and sample standard deviation) on every split, in one table and
// one plot. Re-running a study skips what its experiments finished.
//
// <out>/<level>[_<level>...]/seed<k>/   one experiment per cell and seed
// <out>/study.md, study.csv             the summary
// <out>/study.png                       L2-V on plot_split against plot_factor's x
// <out>/drift.png                       L2-V by window on the last split, a line per
//                                       cell and method (the error's growth along a sequence)
//
// What a cell's number is: for each seed, the mean over the motions (categories
// of the "named motions" evaluation set, tables.hpp) of a method's L2-V on a split;
// then the mean and standard deviation of that over the seeds. Motion capture
// (mocap_* categories) is summarised apart, by its L2-V and its jitter ratio
// (prediction's jitter over the ground truth's).
#pragma once

#include <limits>
#include <map>
#include <string>
#include <vector>

#include "trj/config/json_config.hpp"
#include "trj/eval/tables.hpp"

namespace trj {

/// One level of a factor: what it changes in the base experiment.
struct StudyLevel {
  std::string name;                         ///< in folder names and tables: letters, digits, '.', '-' only
  std::vector<std::string> experiment_set;  ///< overrides of the experiment config (key=value)
  std::vector<std::string> dataset_set;     ///< appended to the experiment's dataset_set
  std::vector<std::string> train_set;       ///< appended to the experiment's train_set
  double x = std::numeric_limits<double>::quiet_NaN();  ///< position on the plot's x axis
  void visit(ConfigVisitor& v);
};

/// A factor of the study (a switch, a budget, a body count) and its levels.
struct StudyFactor {
  std::string name;
  std::vector<StudyLevel> levels;
  void visit(ConfigVisitor& v);
};

struct StudyConfig {
  std::string out = "runs/study";
  std::string experiment;                  ///< the base experiment config file (required)
  std::vector<StudyFactor> factors;        ///< crossed; none: one cell
  std::vector<int> seeds = {0, 1, 2};      ///< one run per cell and seed (train_set "seed=k")
  std::vector<std::string> splits = {"train", "val", "test"};  ///< evaluated, summarised in this order
  /// A method (table row name) the others are compared with: the column
  /// "L2-V / <reference>" on the last split. Empty: no comparison.
  std::string reference;
  std::string plot_factor;                 ///< factor whose levels' x is the plot's x; empty: no plot
  std::string plot_split = "test";
  void visit(ConfigVisitor& v);
};

/// One summarised number: mean and sample standard deviation over the seeds
/// (sd 0 with one seed; n = 0 when no seed had a value).
struct SeedSpread {
  double mean = 0, sd = 0;
  int n = 0;
  std::vector<double> values;  ///< per seed, in the order of StudyConfig::seeds
};

/// The summary of one method in one cell.
struct StudyRow {
  std::vector<std::string> levels;          ///< the cell: one level name per factor
  std::string method;
  std::map<std::string, SeedSpread> l2v;    ///< by split: mean L2-V over the motions, cm
  std::map<std::string, SeedSpread> jitter; ///< by split: mean jitter ratio over the motions
  SeedSpread mocapL2v, mocapJitter;         ///< the last split's motion capture categories
  /// The last split's L2-V by drift window (cm): drift[k] over frames [k W, (k+1) W),
  /// the mean over the motions that reach window k, then over the seeds.
  std::vector<SeedSpread> drift;
  int driftWindow = 0;                      ///< W, frames per window (0: no drift data)
};

/// Summarises `runs` (per seed, the experiment's rows by split) into one row per
/// method, in the methods' order of appearance.
std::vector<StudyRow> summariseCell(const std::vector<std::string>& levels,
                                    const std::vector<std::map<std::string, std::vector<MethodResult>>>& runs,
                                    const std::vector<std::string>& splits);

/// The summary table (Markdown): a row per cell and method, "mean ± sd" cells; then,
/// when the rows have drift windows, the last split's L2-V by window (means).
std::string studyMarkdown(const StudyConfig& config, const std::vector<StudyRow>& rows);
/// Every summarised number, one line per row, split and metric, with the per-seed values.
std::string studyCsv(const StudyConfig& config, const std::vector<StudyRow>& rows);

struct StudyResult {
  std::vector<StudyRow> rows;
  std::vector<std::string> files;  ///< what it wrote
  std::string markdown;
  double seconds = 0;
};

/// Runs (or resumes) every cell and seed, then writes the summary. `origin` names
/// the config in errors. Throws InputError for a bad config or base experiment,
/// and what the experiments throw. `trjExecutable`: as runExperiment's (the
/// experiments' `jobs`); `overwrite`: as runExperiment's.
StudyResult runStudy(const StudyConfig& config, const std::string& origin, bool progress = true,
                     const std::string& trjExecutable = "", bool overwrite = false);

}  // namespace trj
