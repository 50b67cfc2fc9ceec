#include "trj/nn/attention.hpp"

#include <cmath>

#include "trj/nn/layers.hpp"

namespace trj {

JacobianEncoderImpl::JacobianEncoderImpl(const AttentionConfig& c) : config_(c) {
  const int64_t d = 9, hd = int64_t(c.heads) * c.head_dim;
  time_ = register_module("time", torch::nn::Linear(sinusoidalWidth(1, c.time_frequencies), d));
  q_ = register_module("q", torch::nn::Linear(d, hd));
  k_ = register_module("k", torch::nn::Linear(d, hd));
  v_ = register_module("v", torch::nn::Linear(d, hd));
  out_ = register_module("out", torch::nn::Linear(hd, d));
  ff1_ = register_module("ff1", torch::nn::Linear(d, c.feedforward));
  ff2_ = register_module("ff2", torch::nn::Linear(c.feedforward, d));
  norm1_ = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  norm2_ = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  torch::NoGradGuard g;
  for (auto* l : {&time_, &q_, &k_, &v_, &out_, &ff1_, &ff2_}) {
    torch::nn::init::xavier_normal_((*l)->weight);
    torch::nn::init::zeros_((*l)->bias);
  }
}

torch::Tensor JacobianEncoderImpl::forward(const torch::Tensor& seq, const torch::Tensor& times) {
  const int64_t F = seq.size(0), W = seq.size(1), H = config_.heads, D = config_.head_dim;
  torch::Tensor tokens = seq + time_->forward(sinusoidalEncoding(times.unsqueeze(-1), config_.time_frequencies));
  torch::Tensor first = tokens.select(1, 0);                        // (F, 9)
  torch::Tensor q = q_->forward(first).view({F, H, 1, D});
  torch::Tensor k = k_->forward(tokens).view({F, W, H, D}).transpose(1, 2);  // (F, H, W, D)
  torch::Tensor v = v_->forward(tokens).view({F, W, H, D}).transpose(1, 2);
  // One query per face and head: the products are broadcast multiplies and sums,
  // not F * H matrix products of one row each (LibTorch's CPU bmm loops over such
  // tiny matrices one by one: most of a training step's attention time).
  torch::Tensor att = torch::softmax((q * k).sum(-1) / std::sqrt(double(D)), -1);  // (F, H, W)
  bool drop = config_.dropout > 0 && (is_training() || config_.dropout_at_inference);
  if (drop) att = torch::dropout(att, config_.dropout, true);
  torch::Tensor mixed = (att.unsqueeze(-1) * v).sum(-2).reshape({F, H * D});  // (F, H*D)
  torch::Tensor x = norm1_->forward(first + out_->forward(mixed));
  return norm2_->forward(x + ff2_->forward(torch::relu(ff1_->forward(x))));
}

}  // namespace trj
