// The training loss of one window (paper eq. 12-13; docs/method.md section 5):
//   L = L_vertex + alpha L_Jacobian (+ w_beta L_beta),
//   L_vertex   = mean over frames and vertices of |X_t - X_t^GT|^2   (eq. 12)
//   L_Jacobian = mean over frames and faces of |J_t - J_t^GT|^2 (9 entries)
//   L_beta     = mean of (beta' - beta)^2, the beta-predictor's loss (not in the paper)
// Means rather than the paper's plain sums, so that the weights do not depend on
// the mesh's size. VertexODE has no Jacobians: its L_Jacobian is 0.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "trj/config/train_config.hpp"
#include "trj/nn/model.hpp"
#include "trj/train/batching.hpp"

namespace trj {

struct WindowLoss {
  torch::Tensor vertex, jacobian, beta;  ///< scalars (jacobian, beta: 0 when not used)
  torch::Tensor total;                   ///< what backward runs from
};

/// The loss of `out`, the model's output on window `w`.
WindowLoss windowLoss(TrjModel& model, const Window& w, const WindowOutput& out, const TrainConfig& config);

}  // namespace trj
