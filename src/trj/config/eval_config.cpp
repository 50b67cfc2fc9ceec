#include "trj/config/eval_config.hpp"

namespace trj {

void EvalConfig::visit(ConfigVisitor& v) {
  v.field("dataset", dataset, "dataset folder");
  v.field("split", split, "split to evaluate");
  v.field("checkpoints", checkpoints, "checkpoints to evaluate, one per method");
  v.field("names", names, "row names (default by method)");
  v.field("categories", categories, "categories (empty: all)");
  v.field("max_sequences", max_sequences, "sequences per category (0: all)", nonNegative());
  v.field("out", out, "output folder for the tables and previews");
  v.field("preview", preview, "render a contact sheet per category");
  v.field("preview_frames", preview_frames, "frames per contact sheet", Range{1, 64});
  v.field("preview_size", preview_size, "panel size in pixels", Range{64, 4096});
  v.field("wks_cache", wks_cache, "cache WKS on disk");
  v.field("posing_only", posing_only, "also evaluate TRJ checkpoints without their residual (J = J^P)");
  v.field("predicted_betas", predicted_betas, "also evaluate checkpoints that read betas with the predicted beta'");
  if (v.reading()) {
    if (dataset.empty()) throw InputError(v.origin(), "key 'dataset' is required");
    if (checkpoints.empty()) throw InputError(v.origin(), "key 'checkpoints' needs at least one checkpoint");
    if (!names.empty() && names.size() != checkpoints.size())
      throw InputError(v.origin(), "key 'names' must have one name per checkpoint");
  }
}

}  // namespace trj
