#include "trj/nn/beta_predictor.hpp"

namespace trj {

BetaPredictor::BetaPredictor(torch::nn::Module& owner, const ModelConfig& c, int64_t faceWidth) {
  faces_ = owner.register_module("beta_faces", Mlp(mlpWidths(faceWidth, {128}, 128), 1.0, true));
  head_ = owner.register_module("beta_head", Mlp(mlpWidths(128, c.beta_predictor_hidden, c.beta_dims)));
}

torch::Tensor BetaPredictor::forward(const torch::Tensor& faceFeatures, const torch::Tensor& faceAreas) {
  torch::Tensor perFace = faces_->forward(faceFeatures);  // (F, 128)
  torch::Tensor w = faceAreas / faceAreas.sum();
  return head_->forward((perFace * w.unsqueeze(1)).sum(0));  // area-weighted mean
}

}  // namespace trj
