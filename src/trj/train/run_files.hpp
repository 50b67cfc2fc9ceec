// What `trj train` keeps on disk (trainer.hpp lists the run folder): the state a
// checkpoint carries so that --resume continues exactly, the checkpoint's
// metadata (what inference needs to know about the training data), and the
// metrics log.
#pragma once

#include <torch/torch.h>

#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "trj/config/train_config.hpp"
#include "trj/io/dataset.hpp"
#include "trj/nn/model.hpp"
#include "trj/train/batching.hpp"
#include "trj/train/loss.hpp"
#include "trj/train/prepared_data.hpp"

namespace trj {

/// The files of a run folder.
struct RunFiles {
  explicit RunFiles(const std::string& folder);
  std::string folder, config, metrics, latest, best;
  std::string validation;  ///< validation.jsonl (train.validation)
};

/// Everything besides the parameters and the optimizer that a checkpoint must
/// carry to resume exactly.
struct TrainingState {
  int epoch = 0;                                               ///< epochs completed
  std::vector<BatchCursor> lanes;                              ///< one per sequence of the batch
  int64_t step = 0;                                            ///< optimizer steps done
  double bestLoss = std::numeric_limits<double>::infinity();   ///< best epoch mean L_vertex (best.pt)
  double plateauBest = std::numeric_limits<double>::infinity();
  int plateauBad = 0;                                          ///< the plateau schedule's state
  double epochVertex = 0, epochTotal = 0;                      ///< sums over the epoch so far
  int64_t epochWindows = 0;
  double elapsedBefore = 0;                                    ///< seconds trained by earlier processes
  double firstEpochVertex = 0;                                 ///< mean L_vertex of the first epoch
  double bestValidation = std::numeric_limits<double>::infinity();  ///< lowest validation loss so far
  int validationBad = 0;                                       ///< validations since that one
  bool earlyStopped = false;  ///< training ended early (early_stop_vertex_loss, validation patience): resuming trains no more
};

/// Checks the folder for a new run (refused if it holds one, unless `overwrite`,
/// which clears its checkpoints and log) or a resume (latest.pt must exist), and
/// that this process can write there (InputError naming the folder when it is
/// read-only or not permitted). Removes the temporaries a killed process left
/// (removeStaleTemporaries). Returns whether the run resumes. Throws InputError
/// naming the folder (OutputExists for a run not to be replaced).
bool openRunFolder(const RunFiles& run, bool resume, bool overwrite);

/// The metadata every checkpoint of the run starts from: format, the resolved
/// config, the pose size, the skeleton, and train_stats (fps, the bodies' mean
/// bounding box and height, the rest joints, the face count) for inference.
nlohmann::json checkpointMeta(const nlohmann::json& resolvedConfig, const PreparedData& data, const Dataset& dataset);

/// Writes a checkpoint at `path` (atomically): model, optimizer, `meta` plus
/// `state`, the learning rate, the default generator's state and, for each lane
/// mid-sequence, its carried SequenceState (carried[j] for state.lanes[j]).
/// elapsed: seconds trained in all.
void saveTrainingCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer& optimizer,
                            const nlohmann::json& meta, const TrainingState& state, double elapsed,
                            const std::vector<SequenceState>& carried);

/// Loads `path` into the model and optimizer built for the run, and restores
/// `state` (with as many lanes as the checkpoint has: InputError naming the file
/// when that is not state.lanes.size()), the learning rate, the generator and the
/// carried states. Warns when the checkpoint's config differs from `resolvedConfig`.
void resumeTrainingCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer& optimizer,
                              const nlohmann::json& resolvedConfig, TrainingState& state,
                              std::vector<SequenceState>& carried);

/// metrics.jsonl: one JSON line per logged step, appended with one write(2) each, so
/// that a process killed at any moment leaves whole lines.
class MetricsLog {
 public:
  /// Opens `path` for appending; when resuming at `step`, first drops the lines
  /// past it (left by a run that stopped after logging but before its next
  /// checkpoint) and a torn last line, so each step is logged once. Throws
  /// RuntimeFailure naming `path` when it cannot be opened or rewritten.
  MetricsLog(const std::string& path, bool resuming, int64_t step);
  ~MetricsLog();
  MetricsLog(const MetricsLog&) = delete;
  MetricsLog& operator=(const MetricsLog&) = delete;
  void write(int64_t step, int epoch, double loss, const WindowLoss& parts, double lr, double seconds);
  /// loss parts as numbers: vertex, jacobian, beta.
  void write(int64_t step, int epoch, double loss, double vertex, double jacobian, double beta, double lr,
             double seconds);
  /// Any record with a "step" (the validation log's). A write that fails (a full
  /// disk) is undone, so no part of its line stays, and throws RuntimeFailure naming
  /// the file and the reason.
  void write(const nlohmann::json& record);
  void close();

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace trj
