// `trj eval`'s configuration.
#pragma once

#include <string>
#include <vector>

#include "trj/config/json_config.hpp"

namespace trj {

struct EvalConfig {
  std::string dataset;                   ///< dataset folder (required)
  std::string split = "test";            ///< held-out body shapes
  std::vector<std::string> checkpoints;  ///< one per method (required)
  std::vector<std::string> names;        ///< row names; empty: TRJ, NJF(M_t), VertexODE by method
  std::vector<std::string> categories;   ///< empty: all in the split
  int max_sequences = 0;                 ///< per category, 0: all
  std::string out = "out/eval";
  bool preview = true;                   ///< contact sheet per category: ground truth | each method
  int preview_frames = 6;
  int preview_size = 256;
  bool wks_cache = true;
  /// Ablation: also run each TRJ checkpoint with its residual off (J = J^P), as
  /// an extra row "<name> (J^P only)": what the residual adds over its own posing network.
  bool posing_only = false;
  /// Also run each checkpoint that reads betas (TRJ, VertexODE) and has a
  /// beta-predictor with beta' predicted from the mesh instead of the body's true
  /// betas, as an extra row "<name> (predicted betas)": what a user's mesh, which has
  /// no betas, gets (trj retarget predicts them).
  bool predicted_betas = false;
  void visit(ConfigVisitor& v);
};

}  // namespace trj
