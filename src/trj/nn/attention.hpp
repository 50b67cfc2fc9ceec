// The attention encoders A^P and A^R (paper eq. 10-11, docs/method.md section 4): per
// face, a window of 9-d Jacobians plus a sinusoidal encoding of each frame's time
// goes through one encoder layer (2 heads, 32-d keys and values per head, a
// 32-wide feed-forward layer); the first token's output (9 values) is the face's
// encoding of the window.
#pragma once

#include <torch/torch.h>

#include "trj/config/model_config.hpp"

namespace trj {

class JacobianEncoderImpl : public torch::nn::Module {
 public:
  explicit JacobianEncoderImpl(const AttentionConfig& config);
  /// seq: (F, W, 9) Jacobians of one window, times: (W) seconds from the window's
  /// start. Returns (F, 9). Only the first token's query is formed: with a single
  /// layer and only that token's output used, this is exact and W times cheaper.
  torch::Tensor forward(const torch::Tensor& seq, const torch::Tensor& times);

 private:
  AttentionConfig config_;
  torch::nn::Linear time_{nullptr}, q_{nullptr}, k_{nullptr}, v_{nullptr}, out_{nullptr};
  torch::nn::Linear ff1_{nullptr}, ff2_{nullptr};
  torch::nn::LayerNorm norm1_{nullptr}, norm2_{nullptr};
};
TORCH_MODULE(JacobianEncoder);

}  // namespace trj
