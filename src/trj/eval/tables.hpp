// The result tables of `trj eval`: Markdown in the layout of the paper's Table 1
// (docs/method.md section 6) for reading, CSV for machines, and the drift by window.
//
// Methods and categories appear in the order of their first appearance in the
// results. The category name "all" is reserved: it names the results of each method
// pooled over its categories with MetricsAggregator. A missing (method, category)
// pair or an undefined value is printed as "-" in Markdown and left empty in CSV.
// Numbers: 2 decimals for L2-V, L2-N, jitter and drift, 3 for L2-J (Markdown);
// 10 significant digits in CSV.
//
// Eigen only: no LibTorch.
#pragma once

#include <string>
#include <vector>

#include "trj/eval/metrics.hpp"

namespace trj {

/// The metrics of one method on one motion category (pooled over its sequences).
struct MethodResult {
  std::string method;    ///< e.g. "TRJ", "NJF(M_t)", "VertexODE"
  std::string category;  ///< motion category, e.g. "walk"; not "all" (reserved)
  int sequences = 0;     ///< sequences pooled into `values`
  long frames = 0;       ///< frames pooled into `values`
  MetricValues values;
};

/// The evaluation set a category belongs to, for the "by evaluation set" table:
/// "identity" (the rest pose held still), "range sweeps" (sweep_*), "motion
/// capture" (mocap_*: BVH clips on the built-in bodies), "pose coverage"
/// (coverage) and "named motions" (everything else: the procedural motions, or
/// AMASS categories).
std::string evaluationSet(const std::string& category);

/// Rows = methods, one column per evaluation set present (in the order above), each
/// cell "L2-V / L2-J / L2-N / jitter ratio" pooled over the set's categories
/// (frame-weighted, as "all"). Throws as the other tables do.
std::string evaluationSetTableMarkdown(const std::vector<MethodResult>& results);

/// Each method's results pooled over its categories, with category "all", in
/// method order. Throws InputError as the table functions do for bad results.
std::vector<MethodResult> pooledOverCategories(const std::vector<MethodResult>& results);

/// Markdown table of one category ("all" allowed): a "### <category>" heading, then
/// rows = methods, columns L2-V (cm), L2-J, L2-N (deg), jitter ratio, sequences, frames.
/// Throws InputError if a method or category name is empty, a category is called
/// "all", or a (method, category) pair occurs twice.
std::string categoryTableMarkdown(const std::vector<MethodResult>& results,
                                  const std::string& category);

/// The paper's Table 1 layout: rows = methods, one column per category and a last
/// column "all", each cell "L2-V / L2-J / L2-N / jitter ratio". Throws as above.
std::string combinedTableMarkdown(const std::vector<MethodResult>& results);

/// Markdown drift table of one category ("all" pools over categories): rows = methods,
/// columns = window index k, cells = L2-V (cm) over the frames of window k.
/// Throws as above.
std::string driftTableMarkdown(const std::vector<MethodResult>& results,
                               const std::string& category = "all");

/// What `trj eval` prints: the table of every category, then the "all" table, then the
/// combined table, then (when a category is not of the "named motions" set) the
/// table by evaluation set. Throws as above.
std::string resultsMarkdown(const std::vector<MethodResult>& results);

/// One row per method and category (its categories, then "all"), with the header
/// method,category,sequences,frames,l2v_cm,l2j,l2n_deg,jitter_ratio,jitter_pred_cm,
/// jitter_gt_cm,normal_samples,degenerate_normals
/// followed, when the results span an evaluation set other than "named motions", by
/// one row per method and set with category "set:<set name>".
/// Fields are quoted as RFC 4180 asks when they hold a comma, quote or line break.
/// Throws as above.
std::string resultsCsv(const std::vector<MethodResult>& results);

/// The drift in long form, one row per method, category (its categories, then "all")
/// and window, with the header method,category,window,first_frame,frames,l2v_cm
/// (`frames`: frames pooled into that window). Throws as above.
std::string driftCsv(const std::vector<MethodResult>& results);

/// Writes <folder>/metrics.md (resultsMarkdown), metrics.csv (resultsCsv), drift.md
/// (the drift table of every category and of "all") and drift.csv (driftCsv), each
/// atomically; creates the folder. Returns the four paths. Throws as above, and
/// RuntimeFailure if a file cannot be written.
std::vector<std::string> writeResultTables(const std::string& folder,
                                           const std::vector<MethodResult>& results);

}  // namespace trj
