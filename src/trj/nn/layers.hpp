// Building blocks shared by the networks (docs/method.md section 4).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace trj {

/// Linear layers with ReLU between them (none after the last). Weights are
/// xavier-normal (the release's init), biases zero; the last layer's weights are
/// scaled by `outputGain`, so a network starts near its residual's identity.
class MlpImpl : public torch::nn::Module {
 public:
  /// widths = {in, hidden..., out}.
  MlpImpl(const std::vector<int64_t>& widths, double outputGain = 1.0, bool reluAtEnd = false);
  torch::Tensor forward(torch::Tensor x);
  /// Applies the layers after the first to an already-computed first-layer
  /// pre-activation (see SplitInput): relu, then layers 1..n. With consumeInput the
  /// ReLU overwrites firstPreActivation (a temporary the caller no longer reads),
  /// saving a copy of it.
  torch::Tensor forwardFromFirst(torch::Tensor firstPreActivation, bool consumeInput = false);
  /// Applies layers 1..n to the first layer's activation (after its ReLU, e.g.
  /// broadcastAddRelu's output, nn/fused.hpp).
  torch::Tensor forwardFromActivated(torch::Tensor firstActivation);
  /// forwardFromActivated(broadcastAddRelu(perRow, perFrame)) through the fused
  /// broadcastMlp (nn/fused.hpp): perRow (R, h) the first layer's per-row part with
  /// its bias, perFrame (n, h) its per-frame part -> (n, R, out).
  torch::Tensor forwardFromBroadcast(const torch::Tensor& perRow, const torch::Tensor& perFrame);
  torch::nn::Linear first() { return layers_[0]; }
  int64_t inputWidth() const { return widths_.front(); }

 private:
  std::vector<int64_t> widths_;
  bool reluAtEnd_;
  std::vector<torch::nn::Linear> layers_;
};
TORCH_MODULE(Mlp);

/// The first layer of an MLP whose input is a concatenation of parts that vary
/// at different rates (per face, per window, per frame; docs/method.md section 8):
/// W [a | b | c] + bias = W_a a + W_b b + W_c c + bias. Each part is multiplied
/// once at its own rate and the results are broadcast-added. `slices` gives the
/// widths of the parts in input order; part(i, x) multiplies one part.
class SplitInput {
 public:
  SplitInput() = default;
  SplitInput(torch::nn::Linear layer, std::vector<int64_t> slices);
  /// W_i x_i for part i (no bias). x: (..., slices[i]).
  torch::Tensor part(size_t i, const torch::Tensor& x) const;
  torch::Tensor bias() const { return layer_->bias; }

 private:
  torch::nn::Linear layer_{nullptr};
  std::vector<int64_t> offsets_, widths_;
};

/// {in, hidden..., out}: the widths argument of Mlp.
std::vector<int64_t> mlpWidths(int64_t in, const std::vector<int>& hidden, int64_t out);

/// JacFC: a 3x3 matrix (9 values) -> 64 -> 32 code, shared wherever a Jacobian
/// enters a network.
Mlp makeJacFC(int64_t hidden, int64_t out);

/// Sinusoidal encoding: x (..., n) -> (..., n * (1 + 2 * frequencies)) holding
/// x, sin(2^k pi x), cos(2^k pi x) for k < frequencies.
torch::Tensor sinusoidalEncoding(const torch::Tensor& x, int frequencies);
inline int64_t sinusoidalWidth(int64_t n, int frequencies) { return n * (1 + 2 * frequencies); }

/// BetaFC: betas (B) -> sin/cos encoding -> hidden -> out (ReLU between).
class BetaFCImpl : public torch::nn::Module {
 public:
  BetaFCImpl(int64_t betas, int frequencies, int64_t hidden, int64_t out);
  /// betas: (..., any count); zero-padded or cut to the configured count.
  torch::Tensor forward(torch::Tensor betas);
  int64_t betaCount() const { return betas_; }

 private:
  int64_t betas_;
  int frequencies_;
  Mlp mlp_{nullptr};
};
TORCH_MODULE(BetaFC);

/// Zero-pads or cuts the last dimension to n.
torch::Tensor fitLastDim(const torch::Tensor& x, int64_t n);

}  // namespace trj
