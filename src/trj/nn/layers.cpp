#include "trj/nn/layers.hpp"

#include <cmath>

#include "trj/core/error.hpp"
#include "trj/nn/fused.hpp"

namespace trj {

MlpImpl::MlpImpl(const std::vector<int64_t>& widths, double outputGain, bool reluAtEnd)
    : widths_(widths), reluAtEnd_(reluAtEnd) {
  TRJ_ASSERT(widths.size() >= 2, "an MLP needs an input and an output width");
  for (size_t i = 0; i + 1 < widths.size(); ++i) {
    auto layer = register_module("linear" + std::to_string(i), torch::nn::Linear(widths[i], widths[i + 1]));
    torch::NoGradGuard g;
    double gain = i + 2 == widths.size() ? outputGain : 1.0;
    torch::nn::init::xavier_normal_(layer->weight, gain);
    torch::nn::init::zeros_(layer->bias);
    layers_.push_back(layer);
  }
}

torch::Tensor MlpImpl::forward(torch::Tensor x) { return forwardFromFirst(layers_[0]->forward(x), true); }

torch::Tensor MlpImpl::forwardFromFirst(torch::Tensor h, bool consumeInput) {
  if (layers_.size() == 1 && !reluAtEnd_) return h;
  return forwardFromActivated(consumeInput ? torch::relu_(h) : torch::relu(h));
}

torch::Tensor MlpImpl::forwardFromActivated(torch::Tensor h) {
  // ReLU in place on pre-activations nothing else holds (the layers' outputs): their
  // own backward does not read them and ReLU's backward reads its output, so no
  // second copy of the (rows, width) activations is made. Autograd's version
  // counters refuse the call should that ever stop being true.
  for (size_t i = 1; i < layers_.size(); ++i) {
    h = layers_[i]->forward(h);
    if (i + 1 < layers_.size() || reluAtEnd_) h = torch::relu_(h);
  }
  return h;
}

torch::Tensor MlpImpl::forwardFromBroadcast(const torch::Tensor& perRow, const torch::Tensor& perFrame) {
  if (layers_.size() == 1) return broadcastAddRelu(perRow, perFrame);
  std::vector<torch::Tensor> params;
  for (size_t i = 1; i < layers_.size(); ++i) params.push_back(layers_[i]->weight), params.push_back(layers_[i]->bias);
  return broadcastMlp(perRow, perFrame, params, reluAtEnd_);
}

SplitInput::SplitInput(torch::nn::Linear layer, std::vector<int64_t> slices)
    : layer_(std::move(layer)), widths_(std::move(slices)) {
  int64_t off = 0;
  for (int64_t w : widths_) offsets_.push_back(off), off += w;
  TRJ_ASSERT(off == layer_->weight.size(1), "SplitInput: slices must add up to the layer's input width");
}

torch::Tensor SplitInput::part(size_t i, const torch::Tensor& x) const {
  torch::Tensor W = layer_->weight.narrow(1, offsets_[i], widths_[i]);  // (out, w_i)
  return torch::matmul(x, W.t());
}

std::vector<int64_t> mlpWidths(int64_t in, const std::vector<int>& hidden, int64_t out) {
  std::vector<int64_t> w{in};
  for (int h : hidden) w.push_back(h);
  w.push_back(out);
  return w;
}

Mlp makeJacFC(int64_t hidden, int64_t out) { return Mlp(std::vector<int64_t>{9, hidden, out}, 1.0, true); }

torch::Tensor sinusoidalEncoding(const torch::Tensor& x, int frequencies) {
  std::vector<torch::Tensor> parts{x};
  for (int k = 0; k < frequencies; ++k) {
    torch::Tensor s = x * (M_PI * std::pow(2.0, k));
    parts.push_back(torch::sin(s));
    parts.push_back(torch::cos(s));
  }
  return torch::cat(parts, -1);
}

torch::Tensor fitLastDim(const torch::Tensor& x, int64_t n) {
  int64_t have = x.size(-1);
  if (have == n) return x;
  if (have > n) return x.narrow(-1, 0, n);
  auto shape = x.sizes().vec();
  shape.back() = n - have;
  return torch::cat({x, torch::zeros(shape, x.options())}, -1);
}

BetaFCImpl::BetaFCImpl(int64_t betas, int frequencies, int64_t hidden, int64_t out)
    : betas_(betas), frequencies_(frequencies) {
  mlp_ = register_module("mlp", Mlp(std::vector<int64_t>{sinusoidalWidth(betas, frequencies), hidden, out}, 1.0, true));
}

torch::Tensor BetaFCImpl::forward(torch::Tensor betas) {
  return mlp_->forward(sinusoidalEncoding(fitLastDim(betas, betas_), frequencies_));
}

}  // namespace trj
