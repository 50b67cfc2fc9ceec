#include "trj/nn/vertex_ode.hpp"

namespace trj {

VertexOde::VertexOde(torch::nn::Module& owner, const ModelConfig& c, int64_t poseDim)
    : timeFrequencies_(c.time_frequencies) {
  const auto& f = c.features;
  const int64_t E = f.use_wks ? f.wks_energies : 0;
  const int64_t tenc = sinusoidalWidth(1, c.time_frequencies);
  vertexMlp_ = owner.register_module("vertex_mlp", Mlp(mlpWidths(6, f.face_mlp, f.face_out), 1.0, true));
  betaFC_ = owner.register_module("beta_fc", BetaFC(c.beta_dims, c.beta_frequencies, c.beta_hidden, c.beta_out));
  net_ = owner.register_module(
      "vertex_net", Mlp(mlpWidths(f.face_out + E + c.beta_out + poseDim + tenc, c.vertex_ode_hidden, 3), c.output_init_gain));
  in_ = SplitInput(net_->first(), {f.face_out, E, c.beta_out, poseDim, tenc});
}

torch::Tensor VertexOde::forward(const MeshFeatures& mesh, const torch::Tensor& poses, const torch::Tensor& betas,
                                 double dt, torch::Tensor& position) {
  const int64_t W = poses.size(0);
  torch::Tensor t = sinusoidalEncoding((torch::arange(W, torch::kFloat) * float(dt)).unsqueeze(-1), timeFrequencies_);
  // The first layer, split: the per-vertex part once per window, the frame's pose and t per frame.
  torch::Tensor vertexTerm = in_.part(0, vertexMlp_->forward(mesh.vertexInput)) + in_.part(1, mesh.vertexWks) +
                             in_.part(2, betaFC_->forward(betas)) + in_.bias();  // (V, h)
  torch::Tensor frameTerm = in_.part(3, poses) + in_.part(4, t);                  // (W, h)
  torch::Tensor velocity = net_->forwardFromBroadcast(vertexTerm, frameTerm);  // (W, V, 3)
  // Euler: X_k = X_0 + dt * sum_{j<k} v_j.
  torch::Tensor steps = torch::cumsum(velocity, 0) - velocity;
  torch::Tensor X = position.unsqueeze(0) + float(dt) * steps;
  position = position + float(dt) * velocity.sum(0);
  return X - X.mean(1, true);  // centred (VertexODE has no per-component solve)
}

}  // namespace trj
