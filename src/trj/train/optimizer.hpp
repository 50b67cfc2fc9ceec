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

/// The parameters to optimise, in Adam's parameter groups: `base` at the schedule's
/// rate and `scaled` (names starting with an optim.lr_scale_prefixes entry) at
/// optim.lr_scale times it.
struct TrainableParameters {
  std::vector<torch::Tensor> base, scaled;
};

/// All parameters but those whose name starts with a `freeze` prefix, which stop
/// requiring gradients; those starting with a `config.lr_scale_prefixes` entry go to
/// `scaled`. Throws InputError for a prefix that matches nothing, a parameter both
/// frozen and scaled, or a model left with nothing at the base rate.
TrainableParameters trainableParameters(TrjModel& model, const std::vector<std::string>& freeze,
                                        const OptimConfig& config);

/// Adam with the config's lr and weight decay: one parameter group, or two (base,
/// then scaled) with lr_scale_prefixes.
std::unique_ptr<torch::optim::Adam> makeOptimizer(TrainableParameters parameters, const OptimConfig& config);

/// The schedule's rate: the first group's.
double currentLr(torch::optim::Optimizer& optimizer);
/// Sets the first group's rate to lr and any other's to lr * scale (optim.lr_scale).
void setLr(torch::optim::Optimizer& optimizer, double lr, double scale);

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

/// optimizerStep after its backward: the gradients' finiteness check, clipping, the
/// Adam step and the parameters' check (the same errors).
void applyGradients(TrjModel& model, torch::optim::Optimizer& optimizer, const OptimConfig& config, int64_t step,
                    const std::string& sequence, const std::string& stopped);

}  // namespace trj
