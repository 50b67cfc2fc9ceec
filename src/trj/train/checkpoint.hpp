// Checkpoint files (LibTorch archives): the model's parameters, optionally the
// optimizer, a JSON "meta" record (resolved config, pose size, skeleton, step,
// cursors, schedule) and named extra tensors (the carried sequence state, RNG).
#pragma once

#include <torch/torch.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "trj/config/train_config.hpp"
#include "trj/nn/model.hpp"

namespace trj {

/// The checkpoint format this trj writes and reads: meta "format" is
/// "trj-checkpoint" and meta "version" this number. A change to what a checkpoint
/// holds or means (parameter names, the meta record's keys) raises it; loading a
/// checkpoint of another version is refused with both versions named.
constexpr int kCheckpointVersion = 1;

/// `meta` gets "format" and "version" (kCheckpointVersion) unless it has them.
/// Writes atomically (temporary file, fsync, rename): `path` holds the previous
/// checkpoint or the new one, never part of one. RuntimeFailure naming `path` and the
/// reason on I/O errors (a full disk, a read-only folder), the previous file kept.
void saveCheckpoint(const std::string& path, TrjModel& model, torch::optim::Optimizer* optimizer,
                    const nlohmann::json& meta, const std::map<std::string, torch::Tensor>& tensors);

struct LoadedCheckpoint {
  nlohmann::json meta;
  TrainConfig config;     ///< the resolved training config stored in meta
  int64_t poseDim = 0;
  TrjModel model{nullptr};
  std::map<std::string, torch::Tensor> tensors;
};

/// Reads a checkpoint and rebuilds its model. When `optimizer` is given, its
/// state is restored too (the optimizer must be built over model's parameters:
/// pass a factory). Throws InputError naming the file for a missing, corrupt or
/// foreign file, or one of another format version (kCheckpointVersion).
LoadedCheckpoint loadCheckpoint(const std::string& path,
                                const std::function<torch::optim::Optimizer*(TrjModel&)>& makeOptimizer = {});

/// Warm start: copies every parameter and buffer of the checkpoint at `path` into
/// `model` where the name and shape match; returns the names copied. `pose`: the
/// pose representation the model reads (ModelConfig::pose). Throws InputError naming
/// the file when it cannot be read, when nothing matches, or when the checkpoint
/// reads poses another way (rotation_6d and global_rotation_6d have the same size,
/// so the shapes alone would not tell).
std::vector<std::string> warmStart(TrjModel& model, const std::string& path, const std::string& pose);

}  // namespace trj
