#include "trj/nn/model.hpp"

#include <ATen/record_function.h>

#include "trj/nn/poisson_layer.hpp"

namespace trj {

void SequenceState::detach() {
  if (residual.defined()) residual = residual.detach();
  if (previous.defined()) previous = previous.detach();
  if (position.defined()) position = position.detach();
}

TrjModelImpl::TrjModelImpl(const ModelConfig& c, int64_t poseDim) : config_(c), poseDim_(poseDim) {
  // The registration order fixes the order of the random initialisation and of
  // the parameters in checkpoints: keep it.
  const auto& f = c.features;
  const int64_t faceWidth = f.face_out + (f.use_wks ? f.wks_energies : 0);
  auto makeFaceMlp = [&] { return register_module("face_mlp", Mlp(mlpWidths(6, f.face_mlp, f.face_out), 1.0, true)); };
  if (c.method == Method::vertex_ode) {
    vertexOde_.emplace(*this, c, poseDim);
  } else {
    jacFC_ = register_module("jac_fc", makeJacFC(c.jac_hidden, c.jac_out));
    faceMlp_ = makeFaceMlp();
    posing_.emplace(*this, c, faceWidth, poseDim);
    if (c.method == Method::trj) residual_.emplace(*this, c, poseDim);
  }
  if (c.beta_predictor) {
    betaPredictor_.emplace(*this, c, faceWidth);
    if (!faceMlp_) faceMlp_ = makeFaceMlp();
  }
}

SequenceState TrjModelImpl::startSequence(const MeshFeatures& mesh) const {
  SequenceState s;
  if (config_.method == Method::trj) s.residual = torch::zeros({mesh.numFaces(), 9});  // eq. 6: J^R_0 = 0
  if (config_.method == Method::vertex_ode) s.position = mesh.restCentred;
  return s;
}

torch::Tensor TrjModelImpl::faceFeatures(const MeshFeatures& mesh) {
  return torch::cat({faceMlp_->forward(mesh.centroidNormal), mesh.faceWks}, -1);
}

WindowOutput TrjModelImpl::forwardWindow(const MeshFeatures& mesh, const torch::Tensor& poses,
                                         const torch::Tensor& betas, double dt, SequenceState& state) {
  WindowOutput out;
  if (config_.method == Method::vertex_ode) {
    out.X = vertexOde_->forward(mesh, poses, betas, dt, state.position);
  } else {
    const int64_t W = poses.size(0);
    // The scopes name each stage in a profiler trace (benchmarks/train_step_timing
    // --trace); they cost nothing when no profiler runs.
    {
      RECORD_USER_SCOPE("trj::posing");
      out.posing = posing_->forward(mesh, poses, jacFC_, [&] { return faceFeatures(mesh); });  // (W, F, 9)
    }
    out.J = out.posing;
    if (config_.method == Method::trj && residualEnabled_) {
      out.residual = residual_->forward(out.posing, mesh.J0, jacFC_, betas, poses, dt, state.residual, state.previous);
      out.J = out.posing + out.residual;  // eq. 7
    }
    RECORD_USER_SCOPE("trj::poisson");
    out.X = poissonSolve(out.J.view({W, mesh.numFaces(), 3, 3}), mesh.solver);  // eq. 2
  }
  state.window++;
  return out;
}

torch::Tensor TrjModelImpl::predictBetas(const MeshFeatures& mesh) {
  if (!config_.beta_predictor) return {};
  // Where the per-face MLP also feeds f_P, L_beta must not pull it away from what
  // posing needs: the beta-predictor reads the shared features detached.
  torch::Tensor features = faceFeatures(mesh);
  if (config_.method != Method::vertex_ode) features = features.detach();
  return betaPredictor_->forward(features, mesh.faceAreas);
}

}  // namespace trj
