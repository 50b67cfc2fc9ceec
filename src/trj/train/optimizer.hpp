// The optimizer and its learning-rate schedule for `trj train`: Adam over the
// parameters not frozen, one step per window with finiteness checks around it,
// and the schedule (plateau: the release's ReduceLROnPlateau on the epoch's mean
// L_vertex; cosine: from lr to min_lr over the run's steps; constant).
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "trj/config/train_config.hpp"
#include "trj/nn/model.hpp"

namespace trj {

/// The parameters to optimise: all but those whose name starts with a `freeze`
/// prefix, which stop requiring gradients. Throws InputError for a prefix that
/// matches nothing or a model left with nothing to train.
std::vector<torch::Tensor> trainableParameters(TrjModel& model, const std::vector<std::string>& freeze);

/// Adam over `parameters` with the config's lr and weight decay.
std::unique_ptr<torch::optim::Adam> makeOptimizer(std::vector<torch::Tensor> parameters, const OptimConfig& config);

double currentLr(torch::optim::Optimizer& optimizer);
void setLr(torch::optim::Optimizer& optimizer, double lr);

/// Before step `step` (0-based) of `totalSteps`: sets the cosine schedule's rate
/// (from lr at step 0 to min_lr at the last). Other schedules: no change.
void scheduleStep(torch::optim::Optimizer& optimizer, const OptimConfig& config, int64_t step, int64_t totalSteps);

/// After an epoch with mean L_vertex `meanVertex`: the plateau schedule's patience
/// and decay (best and bad: its state, saved in checkpoints). Other schedules: no change.
void scheduleEpoch(torch::optim::Optimizer& optimizer, const OptimConfig& config, double meanVertex,
                   double& plateauBest, int& plateauBad);

/// backward from `loss`, gradient clipping, the Adam step. Throws RuntimeFailure
/// naming the step (1-based), the sequence and then `stopped` for a non-finite
/// gradient or parameter: a diverged model is never checkpointed.
void optimizerStep(TrjModel& model, torch::optim::Optimizer& optimizer, const OptimConfig& config,
                   const torch::Tensor& loss, int64_t step, const std::string& sequence, const std::string& stopped);

}  // namespace trj
