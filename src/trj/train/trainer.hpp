// `trj train`: windows of 32 frames, sequences walked in order with the residual
// state carried (detached) across windows, one Adam step per window (or per
// bptt_windows windows) of each of batch_sequences sequences side by side, loss
// L_vertex + alpha L_Jacobian (+ L_beta) (paper eq. 12-13, docs/method.md section 5).
// As one rank of a data-parallel job (TrainOptions::dist), the step's sequences are
// shared between the ranks and their gradients summed (docs/distributed.md).
//
// The run folder holds
//   config.json                the resolved config (every default filled in)
//   metrics.jsonl              one JSON line per logged step: step, epoch, loss,
//                              vertex, jacobian, beta, lr, time (seconds)
//   checkpoints/latest.pt      model, optimizer, schedule, RNG, cursors, carried state
//   checkpoints/best.pt        the epoch with the lowest mean loss
//   loss.png                   the loss curve (written at the end)
// Checkpoints are written to a temporary file and renamed, by rank 0 only. --resume
// continues exactly where latest.pt stopped (same parameters as an uninterrupted run
// with the same seed on one thread).
#pragma once

#include <string>

#include "trj/config/train_config.hpp"
#include "trj/dist/data_parallel.hpp"

namespace trj {

struct TrainResult {
  int64_t steps = 0;
  int epochs = 0;                 ///< epochs completed
  double lastEpochVertexLoss = 0; ///< mean L_vertex (m^2) of the last complete epoch; 0 when none completed
  double firstEpochVertexLoss = 0;///< mean L_vertex (m^2) of the first complete epoch; 0 when none completed
  /// The epoch in progress when training stopped (max_steps, early stop, SIGINT):
  /// its windows so far and their mean L_vertex (m^2); 0 and 0 when it ended on an
  /// epoch boundary.
  int64_t partialEpochWindows = 0;
  double partialEpochVertexLoss = 0;
  bool earlyStopped = false;
  bool interrupted = false;       ///< SIGINT: a checkpoint was written, resume with --resume
  double seconds = 0;
  std::string runDir;
};

struct TrainOptions {
  std::string runDir;
  bool resume = false;
  bool overwrite = false;  ///< replace an existing run folder that was not asked to resume
  bool progress = true;
  bool plot = true;        ///< write loss.png at the end
  /// This process's place in a data-parallel job (default: alone). Rank 0 writes
  /// the run folder; every rank reads it when resuming.
  DistEnv dist;
};

/// The mean vertex loss of what was trained, for a log line: "first epoch X, last
/// epoch Y", "its one epoch X", "X over N windows (no epoch completed)", with the
/// unfinished epoch's mean after the complete ones; "no step trained" when empty.
std::string describeVertexLoss(const TrainResult& result);

/// `result` as JSON (steps, epochs, seconds, the first and last epochs' mean vertex
/// loss, the unfinished epoch's windows and mean, early_stopped, interrupted,
/// run_dir): what `trj train --result` writes.
nlohmann::json trainResultToJson(const TrainResult& result);
/// The inverse; throws InputError naming `origin` for a missing or mistyped key.
TrainResult trainResultFromJson(const nlohmann::json& j, const std::string& origin);

/// Trains as `config` says. Throws InputError for a bad dataset or a run folder
/// that exists (without resume/overwrite), RuntimeFailure when a loss or gradient
/// is non-finite (the last good checkpoint is kept and named in the message).
TrainResult train(const TrainConfig& config, const TrainOptions& options);

}  // namespace trj
