// The VertexODE baseline (paper section 4; docs/method.md section 5): no
// Jacobians and no Poisson solve. Per vertex and frame, a network predicts the
// vertex's velocity from its features (an MLP on position and normal, plus WKS),
// the body shape, the frame's joint angles and the time in the window; positions
// are Euler-integrated from the rest mesh and carried across windows:
//   X_k = X_0 + dt * sum_{j<k} v_j.
#pragma once

#include <torch/torch.h>

#include "trj/config/model_config.hpp"
#include "trj/nn/layers.hpp"
#include "trj/nn/mesh_features.hpp"

namespace trj {

class VertexOde {
 public:
  /// Registers "vertex_mlp", "beta_fc" and "vertex_net" in `owner`, in that order.
  VertexOde(torch::nn::Module& owner, const ModelConfig& config, int64_t poseDim);

  /// Positions of one window, (W, V, 3), each component centred. poses:
  /// (W, poseDim); betas: (B); dt: seconds between frames. position: (V, 3) X at the
  /// window's first frame (mesh.restCentred at a sequence's start), advanced to the
  /// next window's first frame (graph attached).
  torch::Tensor forward(const MeshFeatures& mesh, const torch::Tensor& poses, const torch::Tensor& betas, double dt,
                        torch::Tensor& position);

 private:
  int timeFrequencies_ = 0;
  Mlp vertexMlp_{nullptr}, net_{nullptr};
  BetaFC betaFC_{nullptr};
  SplitInput in_;
};

}  // namespace trj
