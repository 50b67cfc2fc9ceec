// `trj train`'s configuration (configs/*.json). Paths are relative to the current
// directory.
#pragma once

#include <string>
#include <vector>

#include "trj/config/json_config.hpp"
#include "trj/config/model_config.hpp"

namespace trj {

struct DataConfig {
  std::string dataset;                  ///< folder written by trj make-dataset (required)
  std::string split = "train";
  std::vector<std::string> categories;  ///< empty: all
  int max_sequences = 0;                ///< 0: all
  void visit(ConfigVisitor& v);
};

struct OptimConfig {
  double lr = 1e-3;                     ///< Adam (release)
  double weight_decay = 0;
  /// "plateau" (release: ReduceLROnPlateau; best.pt is the epoch of the lowest mean
  /// vertex loss), "constant", or "cosine" (per step from lr down to min_lr at the
  /// last step, max_steps or epochs; best.pt is the final model)
  std::string schedule = "plateau";
  double plateau_factor = 0.7;
  int plateau_patience = 2;             ///< epochs without improvement (of the mean vertex loss) before the lr drops
  double min_lr = 1e-6;
  double grad_clip = 0;                 ///< max gradient norm, 0 = off
  /// Staged training: parameters whose name starts with one of `lr_scale_prefixes`
  /// (e.g. "posing", "face_mlp" for f_P) learn at lr_scale times the schedule's rate,
  /// instead of being frozen. Empty: one rate for all.
  std::vector<std::string> lr_scale_prefixes;
  double lr_scale = 1.0;
  void visit(ConfigVisitor& v);
};

struct LossConfig {
  double alpha = 0.05;                  ///< Jacobian loss weight (paper 0.05, release 0.1)
  double beta_weight = 1.0;             ///< weight of L_beta
  void visit(ConfigVisitor& v);
};

/// Validation on held-out bodies during training, for model selection and early
/// stopping: every `every` steps, the mean vertex loss (L_vertex, m^2) over the
/// whole sequences of `split` (windows in order, the state carried as at inference,
/// ground-truth betas), logged to <run>/validation.jsonl. best.pt is then the model
/// of the lowest validation loss, whatever the schedule. Off by default (every 0).
struct ValidationConfig {
  int64_t every = 0;         ///< steps between validations; 0: off
  std::string split = "val";
  int patience = 0;          ///< validations without a new best before training stops; 0: never early
  int max_sequences = 0;     ///< at most this many sequences of the split; 0: all
  void visit(ConfigVisitor& v);
};

/// Data-parallel training (`trj train` as one rank of WORLD_SIZE > 1, or --nproc):
/// docs/distributed.md.
struct DistributedConfig {
  /// Seconds a rank waits for the others (meeting, each collective) before it stops
  /// with an error naming itself and the call: a rank that died or hangs.
  double timeout_seconds = 300;
  /// Gradients are summed over the ranks in buckets of at most this many MiB, one
  /// all-reduce each.
  double bucket_mib = 25;
  void visit(ConfigVisitor& v);
};

struct TrainConfig {
  DataConfig data;
  ModelConfig model;
  OptimConfig optim;
  LossConfig loss;
  int epochs = 100;
  int64_t max_steps = 0;                ///< stop after this many optimizer steps, 0 = no limit
  double early_stop_vertex_loss = 0;    ///< stop when an epoch's mean L_vertex is below this (paper: 3e-4), 0 = off
  ValidationConfig validation;
  int64_t seed = 0;
  int64_t checkpoint_every = 200;       ///< steps between "latest" checkpoints (also at every epoch end)
  int64_t log_every = 1;                ///< steps between metrics-log lines
  /// Truncated backpropagation through time: the state carried across windows
  /// (J^R, A^R's tokens, VertexODE's positions) is cut every this many windows of a
  /// sequence, and one optimizer step takes the mean loss of those windows, so
  /// that f_R is trained for its effect on later windows (1: cut at every window,
  /// one step a window).
  int bptt_windows = 1;
  /// The global batch: sequences trained side by side in one optimizer step, each
  /// in its own lane with its own carried state (lane j walks the epoch's order from
  /// position j in strides of batch_sequences). A step's loss is the mean over all
  /// the lanes' windows of that step. With several ranks, rank r trains the lanes
  /// j = r mod WORLD_SIZE; the result does not depend on the number of ranks (up to
  /// floating-point summation order). 1: one sequence a step (the release's).
  int batch_sequences = 1;
  DistributedConfig distributed;
  /// Training only: Gaussian noise of this standard deviation added to the body's
  /// betas each window, and the probability that a window's betas are zeroed: so
  /// that f_R cannot key a static correction on the few training bodies' betas.
  double beta_noise = 0;
  double beta_dropout = 0;
  bool wks_cache = true;                ///< cache WKS on disk (io/feature_cache.hpp)
  /// Warm start: a checkpoint whose parameters initialise every parameter of this
  /// model with the same name and shape (release: TRJ's posing network and face
  /// features start from a trained NJF(M_t), its `primary.preload`). Empty: none.
  /// Not used when resuming (the run's own checkpoint then holds everything).
  std::string init_from;
  /// Parameter-name prefixes kept fixed (not optimised), e.g. ["posing.", "face_mlp."]
  /// to train TRJ's residual on top of a warm-started posing network. Empty: none.
  std::vector<std::string> freeze;
  void visit(ConfigVisitor& v);
};

/// Reads a training config file with --set overrides applied. InputError names the
/// file and key.
TrainConfig loadTrainConfig(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace trj
