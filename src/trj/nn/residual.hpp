// f_R, the temporal residual of TRJ (paper eq. 8-9; docs/method.md section 4):
// per face, the rate of change of the residual Jacobian
//   dJ^R/dt = f_R(J0, E^P_W, E^R_{W-1}, beta, t)                      (eq. 8)
// conditioned on two attention encodings of whole windows (eq. 10-11, in
// attention.hpp): E^P_W of the current window's J^P, and E^R_{W-1} of the previous
// window's J^R (the rest Jacobians J0 for a sequence's first window). J^R is
// integrated over time with Euler steps from J^R = 0 at the sequence's start
// (eq. 6), carried across window boundaries:
//   J^R_k = J^R_0 + dt * sum_{j<k} f_R(t_j)                           (eq. 9)
// t is the time from the window's start, so f_R's only per-frame input is t
// (model.residual_frame_input adds the frame's pose or J^P, a departure).
#pragma once

#include <torch/torch.h>

#include "trj/config/model_config.hpp"
#include "trj/nn/attention.hpp"
#include "trj/nn/layers.hpp"

namespace trj {

class ResidualNetwork {
 public:
  /// Registers A^P ("encoder_p"), A^R ("encoder_r", unless attention.shared), the
  /// beta encoder ("beta_fc") and f_R ("residual") in `owner`, in that order.
  /// poseDim: pose values per frame (read with residual_frame_input "pose").
  ResidualNetwork(torch::nn::Module& owner, const ModelConfig& config, int64_t poseDim);

  /// J^R of one window, (W, F, 9). JP: (W, F, 9) this window's J^P; J0: (F, 9);
  /// jacFC: the JacFC shared with f_P, applied to J0 and to both encodings;
  /// betas: (B); poses: (W, poseDim), read only with residual_frame_input "pose";
  /// dt: seconds between frames. What crosses the window boundary,
  /// advanced to the next window (graph attached): `residual` (F, 9), J^R at the
  /// window's first frame (zeros at a sequence's start), and `previous` (F, W', 9),
  /// what A^R reads (undefined before the first window; afterwards this window's
  /// J^R (paper) or J^P + J^R (attention.residual_input "full", the release)).
  torch::Tensor forward(const torch::Tensor& JP, const torch::Tensor& J0, Mlp& jacFC, const torch::Tensor& betas,
                        const torch::Tensor& poses, double dt, torch::Tensor& residual, torch::Tensor& previous);

 private:
  AttentionConfig attention_;
  int timeFrequencies_ = 0;
  std::string frameInput_;  // residual_frame_input
  JacobianEncoder encP_{nullptr}, encR_{nullptr};
  BetaFC betaFC_{nullptr};
  Mlp net_{nullptr};
  SplitInput in_;
};

}  // namespace trj
