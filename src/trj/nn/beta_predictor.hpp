// The beta-predictor (docs/method.md section 4): at inference a user's mesh has
// no SMPL shape, so f_R's body-shape input beta' is predicted from the mesh's own
// per-face features, pooled over faces (area-weighted mean), and trained with
// L_beta against the training bodies' betas.
#pragma once

#include <torch/torch.h>

#include "trj/config/model_config.hpp"
#include "trj/nn/layers.hpp"

namespace trj {

class BetaPredictor {
 public:
  /// Registers "beta_faces" and "beta_head" in `owner`. faceWidth: width of the
  /// per-face features it reads.
  BetaPredictor(torch::nn::Module& owner, const ModelConfig& config, int64_t faceWidth);

  /// beta' (beta_dims). faceFeatures: (F, faceWidth); faceAreas: (F).
  torch::Tensor forward(const torch::Tensor& faceFeatures, const torch::Tensor& faceAreas);

 private:
  Mlp faces_{nullptr}, head_{nullptr};
};

}  // namespace trj
