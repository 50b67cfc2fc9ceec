// `trj eval`: every checkpoint on a dataset's split, metrics per motion category
// (eval/metrics.hpp), tables in Markdown and CSV (eval/tables.hpp), and a contact
// sheet per category comparing the ground truth with every method.
#pragma once

#include <string>
#include <vector>

#include "trj/config/eval_config.hpp"
#include "trj/eval/tables.hpp"

namespace trj {

struct EvalResult {
  std::vector<MethodResult> results;
  std::vector<std::string> files;   ///< tables and previews written
  std::string markdown;             ///< what is printed
};

/// Runs the evaluation. Throws InputError for a bad dataset, checkpoint or a
/// checkpoint whose skeleton or pose size does not fit the dataset. Earlier tables
/// or previews in config.out are replaced only with `overwrite`, else OutputExists
/// (exit 1) names the folder before any work.
EvalResult evaluate(const EvalConfig& config, bool progress = true, bool overwrite = false);

}  // namespace trj
