#include "trj/nn/model.hpp"

#include "trj/nn/poisson_layer.hpp"

namespace trj {

namespace {
std::vector<int64_t> widths(int64_t in, const std::vector<int>& hidden, int64_t out) {
  std::vector<int64_t> w{in};
  for (int h : hidden) w.push_back(h);
  w.push_back(out);
  return w;
}
// Rows (frames x faces) per chunk of the per-frame MLPs when no graph is kept
// (inference): the (32 frames, 13,776 faces, 512) activations of a whole window
// would take 900 MB; 32,768 rows of 512 floats take 64 MB.
constexpr int64_t kInferenceRows = 32768;
int64_t framesPerChunk(int64_t elements) { return std::max<int64_t>(1, kInferenceRows / std::max<int64_t>(1, elements)); }
// Faces per chunk of the attention encoders at inference: their keys and values
// are (faces, frames, heads x head_dim), 113 MB each on a 13,776-face mesh.
constexpr int64_t kInferenceFaceChunk = 2048;

// f(x) on the whole of `x` while a graph is kept, else on slices of `chunk` along
// dimension `dim`, concatenated: the same values with a fraction of the memory.
template <typename Fn>
torch::Tensor chunked(const torch::Tensor& x, int64_t dim, int64_t chunk, const Fn& f) {
  if (torch::GradMode::is_enabled() || x.size(dim) <= chunk) return f(x);
  std::vector<torch::Tensor> parts;
  for (int64_t s = 0; s < x.size(dim); s += chunk) parts.push_back(f(x.narrow(dim, s, std::min(chunk, x.size(dim) - s))));
  return torch::cat(parts, dim);
}
}  // namespace

void SequenceState::detach() {
  if (residual.defined()) residual = residual.detach();
  if (previous.defined()) previous = previous.detach();
  if (position.defined()) position = position.detach();
}

TrjModelImpl::TrjModelImpl(const ModelConfig& c, int64_t poseDim) : config_(c), poseDim_(poseDim) {
  const auto& f = c.features;
  const int64_t E = f.use_wks ? f.wks_energies : 0;
  const int64_t tenc = sinusoidalWidth(1, c.time_frequencies);
  const double gain = c.output_init_gain;
  if (c.method == "vertex_ode") {
    vertexMlp_ = register_module("vertex_mlp", Mlp(widths(6, f.face_mlp, f.face_out), 1.0, true));
    betaFC_ = register_module("beta_fc", BetaFC(c.beta_dims, c.beta_frequencies, c.beta_hidden, c.beta_out));
    vertexNet_ = register_module("vertex_net", Mlp(widths(f.face_out + E + c.beta_out + poseDim + tenc, c.vertex_ode_hidden, 3), gain));
    vertexIn_ = SplitInput(vertexNet_->first(), {f.face_out, E, c.beta_out, poseDim, tenc});
  } else {
    jacFC_ = register_module("jac_fc", makeJacFC(c.jac_hidden, c.jac_out));
    faceMlp_ = register_module("face_mlp", Mlp(widths(6, f.face_mlp, f.face_out), 1.0, true));
    posing_ = register_module("posing", Mlp(widths(c.jac_out + f.face_out + E + poseDim, c.posing_hidden, 9), gain));
    posingIn_ = SplitInput(posing_->first(), {c.jac_out, f.face_out + E, poseDim});
    if (c.method == "trj") {
      encP_ = register_module("encoder_p", JacobianEncoder(c.attention));
      if (!c.attention.shared) encR_ = register_module("encoder_r", JacobianEncoder(c.attention));
      betaFC_ = register_module("beta_fc", BetaFC(c.beta_dims, c.beta_frequencies, c.beta_hidden, c.beta_out));
      residualNet_ = register_module("residual", Mlp(widths(3 * c.jac_out + c.beta_out + tenc, c.residual_hidden, 9),
                                                     c.residual_init_gain));
      residualIn_ = SplitInput(residualNet_->first(), {c.jac_out, c.jac_out, c.jac_out, c.beta_out, tenc});
    }
  }
  if (c.beta_predictor) {
    betaFaces_ = register_module("beta_faces", Mlp(widths(f.face_out + E, {128}, 128), 1.0, true));
    betaHead_ = register_module("beta_head", Mlp(widths(128, c.beta_predictor_hidden, c.beta_dims)));
    if (!faceMlp_) faceMlp_ = register_module("face_mlp", Mlp(widths(6, f.face_mlp, f.face_out), 1.0, true));
  }
}

SequenceState TrjModelImpl::startSequence(const MeshFeatures& mesh) const {
  SequenceState s;
  if (config_.method == "trj") s.residual = torch::zeros({mesh.numFaces(), 9});
  if (config_.method == "vertex_ode") s.position = mesh.restCentred;
  return s;
}

torch::Tensor TrjModelImpl::faceFeatures(const MeshFeatures& mesh) {
  return torch::cat({faceMlp_->forward(mesh.centroidNormal), mesh.faceWks}, -1);
}

torch::Tensor TrjModelImpl::timeFeatures(int64_t W, double dt) const {
  torch::Tensor t = torch::arange(W, torch::kFloat) * float(dt);
  return sinusoidalEncoding(t.unsqueeze(-1), config_.time_frequencies);
}

torch::Tensor TrjModelImpl::posingJacobians(const MeshFeatures& mesh, const torch::Tensor& poses) {
  // f_P's first layer, split: the per-face part once per call, the pose part per frame.
  torch::Tensor faceTerm = posingIn_.part(0, jacFC_->forward(mesh.J0)) +
                           posingIn_.part(1, faceFeatures(mesh)) + posingIn_.bias();   // (F, h)
  torch::Tensor poseTerm = posingIn_.part(2, poses);                                     // (W, h)
  // rest_anchor: Delta(p) - Delta(rest), so that the rest pose gives J0 exactly. Every
  // pose representation is zero at rest, so the rest frame's pose term is zero.
  torch::Tensor restDelta = config_.rest_anchor ? posing_->forwardFromFirst(faceTerm) : torch::Tensor();  // (F, 9)
  return chunked(poseTerm, 0, framesPerChunk(mesh.numFaces()), [&](const torch::Tensor& p) {
    torch::Tensor delta = posing_->forwardFromFirst(faceTerm.unsqueeze(0) + p.unsqueeze(1));
    return mesh.J0 + (restDelta.defined() ? delta - restDelta.unsqueeze(0) : delta);  // J^P = J0 + Delta
  });
}

WindowOutput TrjModelImpl::forwardWindow(const MeshFeatures& mesh, const torch::Tensor& poses,
                                         const torch::Tensor& betas, double dt, SequenceState& state) {
  const int64_t W = poses.size(0);
  WindowOutput out;
  torch::Tensor tfeat = timeFeatures(W, dt);
  if (config_.method == "vertex_ode") {
    torch::Tensor vertexTerm = vertexIn_.part(0, vertexMlp_->forward(mesh.vertexInput)) +
                               vertexIn_.part(1, mesh.vertexWks) +
                               vertexIn_.part(2, betaFC_->forward(betas)) + vertexIn_.bias();  // (V, h)
    torch::Tensor frameTerm = vertexIn_.part(3, poses) + vertexIn_.part(4, tfeat);              // (W, h)
    torch::Tensor velocity = chunked(frameTerm, 0, framesPerChunk(vertexTerm.size(0)), [&](const torch::Tensor& f) {
      return vertexNet_->forwardFromFirst(vertexTerm.unsqueeze(0) + f.unsqueeze(1));
    });  // (W, V, 3)
    // Euler: X_k = X_0 + dt * sum_{j<k} v_j.
    torch::Tensor steps = torch::cumsum(velocity, 0) - velocity;
    torch::Tensor X = state.position.unsqueeze(0) + float(dt) * steps;
    state.position = state.position + float(dt) * velocity.sum(0);
    out.X = X - X.mean(1, true);  // centred (VertexODE has no per-component solve)
    state.window++;
    return out;
  }

  torch::Tensor JP = posingJacobians(mesh, poses);  // (W, F, 9)
  out.posing = JP;
  torch::Tensor J = JP;
  if (config_.method == "trj" && residualEnabled_) {
    const auto& a = config_.attention;
    torch::Tensor times = torch::arange(W, torch::kFloat) * float(dt);
    torch::Tensor seqP = JP.transpose(0, 1);  // (F, W, 9)
    torch::Tensor seqR = state.previous.defined() ? state.previous
                                                  : mesh.J0.unsqueeze(1).expand({mesh.numFaces(), W, 9});
    torch::Tensor timesR = torch::arange(seqR.size(1), torch::kFloat) * float(dt);
    JacobianEncoder& encR = a.shared ? encP_ : encR_;
    torch::Tensor EP = chunked(seqP, 0, kInferenceFaceChunk, [&](const torch::Tensor& x) { return encP_->forward(x, times); });
    torch::Tensor ER = chunked(seqR, 0, kInferenceFaceChunk, [&](const torch::Tensor& x) { return encR->forward(x, timesR); });
    if (a.detach) EP = EP.detach(), ER = ER.detach();
    // f_R's first layer: the per-face-and-window part once per window, t per frame.
    torch::Tensor windowTerm = residualIn_.part(0, jacFC_->forward(mesh.J0)) +
                               residualIn_.part(1, jacFC_->forward(EP)) +
                               residualIn_.part(2, jacFC_->forward(ER)) +
                               residualIn_.part(3, betaFC_->forward(betas)) + residualIn_.bias();  // (F, h)
    torch::Tensor rate = chunked(residualIn_.part(4, tfeat), 0, framesPerChunk(mesh.numFaces()), [&](const torch::Tensor& t) {
      return residualNet_->forwardFromFirst(windowTerm.unsqueeze(0) + t.unsqueeze(1));
    });  // (W, F, 9)
    // Euler (paper eq. 7): J^R_k = J^R_0 + dt * sum_{j<k} f_R(t_j); J^R at a sequence's start is 0.
    torch::Tensor JR = state.residual.unsqueeze(0) + float(dt) * (torch::cumsum(rate, 0) - rate);
    state.residual = state.residual + float(dt) * rate.sum(0);
    J = JP + JR;
    out.residual = JR;
    state.previous = (a.residual_input == "full" ? J : JR).transpose(0, 1);
  }
  out.J = J;
  out.X = poissonSolve(J.view({W, mesh.numFaces(), 3, 3}), mesh.solver);
  state.window++;
  return out;
}

torch::Tensor TrjModelImpl::predictBetas(const MeshFeatures& mesh) {
  if (!config_.beta_predictor) return {};
  // Where the per-face MLP also feeds f_P, L_beta must not pull it away from what
  // posing needs: the beta-predictor reads the shared features detached.
  torch::Tensor features = faceFeatures(mesh);
  if (config_.method != "vertex_ode") features = features.detach();
  torch::Tensor perFace = betaFaces_->forward(features);                    // (F, 128)
  torch::Tensor w = mesh.faceAreas / mesh.faceAreas.sum();
  return betaHead_->forward((perFace * w.unsqueeze(1)).sum(0));             // area-weighted mean
}

}  // namespace trj
