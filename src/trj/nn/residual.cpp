#include "trj/nn/residual.hpp"

#include <ATen/record_function.h>

#include <optional>

#include "trj/nn/chunking.hpp"

namespace trj {

ResidualNetwork::ResidualNetwork(torch::nn::Module& owner, const ModelConfig& c, int64_t poseDim)
    : attention_(c.attention), timeFrequencies_(c.time_frequencies), frameInput_(c.residual_frame_input) {
  encP_ = owner.register_module("encoder_p", JacobianEncoder(c.attention));
  if (!c.attention.shared) encR_ = owner.register_module("encoder_r", JacobianEncoder(c.attention));
  betaFC_ = owner.register_module("beta_fc", BetaFC(c.beta_dims, c.beta_frequencies, c.beta_hidden, c.beta_out));
  const int64_t tenc = sinusoidalWidth(1, c.time_frequencies);
  std::vector<int64_t> parts{c.jac_out, c.jac_out, c.jac_out, c.beta_out, tenc};
  if (frameInput_ == "pose") parts.push_back(poseDim);
  if (frameInput_ == "posing") parts.push_back(c.jac_out);
  int64_t in = 0;
  for (int64_t w : parts) in += w;
  net_ = owner.register_module("residual", Mlp(mlpWidths(in, c.residual_hidden, 9), c.residual_init_gain));
  in_ = SplitInput(net_->first(), parts);
}

torch::Tensor ResidualNetwork::forward(const torch::Tensor& JP, const torch::Tensor& J0, Mlp& jacFC,
                                       const torch::Tensor& betas, const torch::Tensor& poses, double dt,
                                       torch::Tensor& residual, torch::Tensor& previous) {
  const int64_t W = JP.size(0), F = JP.size(1);
  // The encodings of eq. 10-11: A^P over this window's J^P, A^R over the previous
  // window's J^R (before the first window J0, or zeros with first_window "zeros"),
  // each with its frames' times.
  torch::Tensor times = torch::arange(W, torch::kFloat) * float(dt);
  torch::Tensor seqP = JP.transpose(0, 1);  // (F, W, 9)
  torch::Tensor seqR = previous.defined()                       ? previous
                       : attention_.first_window == "zeros" ? torch::zeros({F, W, 9})
                                                            : J0.unsqueeze(1).expand({F, W, 9});
  torch::Tensor timesR = torch::arange(seqR.size(1), torch::kFloat) * float(dt);
  JacobianEncoder& encR = attention_.shared ? encP_ : encR_;
  using chunking::chunked;
  using chunking::kInferenceFaceChunk;
  std::optional<at::RecordFunction> scope;  // profiler scopes (see model.cpp)
  auto stage = [&](const char* name) {
    scope.reset();
    scope.emplace(at::RecordScope::USER_SCOPE);
    if (scope->isActive()) scope->before(name);
  };
  stage("trj::encoders");
  torch::Tensor EP = chunked(seqP, 0, kInferenceFaceChunk, [&](const torch::Tensor& x) { return encP_->forward(x, times); });
  torch::Tensor ER = chunked(seqR, 0, kInferenceFaceChunk, [&](const torch::Tensor& x) { return encR->forward(x, timesR); });
  if (attention_.detach) EP = EP.detach(), ER = ER.detach();

  stage("trj::residual");
  // f_R (eq. 8). Its first layer, split: the per-face-and-window part once per
  // window, the time t (and the optional per-frame input) per frame.
  torch::Tensor windowTerm = in_.part(0, jacFC->forward(J0)) + in_.part(1, jacFC->forward(EP)) +
                             in_.part(2, jacFC->forward(ER)) + in_.part(3, betaFC_->forward(betas)) +
                             in_.bias();  // (F, h)
  torch::Tensor frameTerm = in_.part(4, sinusoidalEncoding(times.unsqueeze(-1), timeFrequencies_));  // (W, h)
  if (frameInput_ == "pose") frameTerm = frameTerm + in_.part(5, poses);
  // The whole window through broadcastMlp; "posing" adds a per-face-and-frame term,
  // chunked by frames at inference.
  const torch::Tensor frames = torch::arange(W, torch::kLong);
  torch::Tensor rate = frameInput_ != "posing" ? net_->forwardFromBroadcast(windowTerm, frameTerm)
                       : chunked(frames, 0, chunking::framesPerChunk(F), [&](const torch::Tensor& idx) {
    const int64_t first = idx[0].item<int64_t>(), n = idx.size(0);
    torch::Tensor x = windowTerm.unsqueeze(0) + frameTerm.narrow(0, first, n).unsqueeze(1);  // (n, F, h)
    x = x + in_.part(5, jacFC->forward(JP.narrow(0, first, n)));
    return net_->forwardFromFirst(x, true);
  });  // (W, F, 9): dJ^R/dt at each frame

  // Euler (eq. 9): J^R_k = J^R_0 + dt * sum_{j<k} f_R(t_j), J^R_0 carried from the
  // previous window (zero at the sequence's start, eq. 6).
  torch::Tensor JR = residual.unsqueeze(0) + float(dt) * (torch::cumsum(rate, 0) - rate);
  residual = residual + float(dt) * rate.sum(0);
  const double scale = attention_.residual_token_scale;
  torch::Tensor tokens = scale == 1.0 ? JR : JR * float(scale);
  previous = (attention_.residual_input == "full" ? JP + tokens : tokens).transpose(0, 1);
  return JR;
}

}  // namespace trj
