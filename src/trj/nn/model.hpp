// The networks of Temporal Residual Jacobians and its two baselines as one
// module, chosen by ModelConfig::method (docs/method.md sections 4 and 5). It
// composes the paper's parts, each in its own file:
//   posing.hpp      f_P: J^P_t = J0 + f_P(J0, M_t, C)                  (eq. 4-5)
//   residual.hpp    f_R and its Euler integration to J^R                (eq. 8-9)
//   attention.hpp   the window encoders A^P, A^R it reads               (eq. 10-11)
//   vertex_ode.hpp  the VertexODE baseline
//   beta_predictor.hpp  beta' from the mesh's own features
// and here: J_t = J^P_t + J^R_t (eq. 7; NJF(M_t): J_t = J^P_t), then X_t by the
// Poisson solve (eq. 2, poisson_layer.hpp). Work runs window by window (32 frames
// by default); the state that crosses a window boundary is held in SequenceState.
#pragma once

#include <torch/torch.h>

#include <optional>

#include "trj/config/model_config.hpp"
#include "trj/nn/beta_predictor.hpp"
#include "trj/nn/layers.hpp"
#include "trj/nn/mesh_features.hpp"
#include "trj/nn/posing.hpp"
#include "trj/nn/residual.hpp"
#include "trj/nn/vertex_ode.hpp"

namespace trj {

/// What one sequence carries from window to window.
struct SequenceState {
  torch::Tensor residual;    ///< (F, 9) J^R at the next window's first frame (trj)
  torch::Tensor previous;    ///< (F, W', 9) what A^R reads next (undefined: first window)
  torch::Tensor position;    ///< (V, 3) X at the next window's first frame (vertex_ode)
  int64_t window = 0;        ///< windows done
  /// Cuts the graph at the boundary (training carries the state detached).
  void detach();
};

struct WindowOutput {
  torch::Tensor X;         ///< (W, V, 3) positions, each component centred
  torch::Tensor J;         ///< (W, F, 9) final Jacobians (undefined for vertex_ode)
  torch::Tensor posing;    ///< (W, F, 9) J^P (undefined for vertex_ode)
  torch::Tensor residual;  ///< (W, F, 9) J^R (trj only)
};

class TrjModelImpl : public torch::nn::Module {
 public:
  /// `poseDim`: numbers per frame in the pose input (3 per non-root joint).
  TrjModelImpl(const ModelConfig& config, int64_t poseDim);

  /// One window. poses (W, poseDim), betas (B) (cut or padded to beta_dims),
  /// dt seconds between frames. Updates `state` for the next window (with the
  /// graph attached: call state.detach() between optimizer steps).
  WindowOutput forwardWindow(const MeshFeatures& mesh, const torch::Tensor& poses,
                             const torch::Tensor& betas, double dt, SequenceState& state);

  /// A fresh state for a sequence on `mesh`.
  SequenceState startSequence(const MeshFeatures& mesh) const;

  /// The beta-predictor: geometry features pooled over faces -> beta' (beta_dims).
  /// Undefined tensor when beta_predictor is off.
  torch::Tensor predictBetas(const MeshFeatures& mesh);

  const ModelConfig& config() const { return config_; }
  int64_t poseDim() const { return poseDim_; }
  bool usesJacobians() const { return config_.method != Method::vertex_ode; }

  /// Ablation (trj only): with the residual off, forwardWindow returns J = J^P and
  /// its solve, the posing network of a TRJ model on its own. On by default.
  void setResidualEnabled(bool enabled) { residualEnabled_ = enabled; }
  bool residualEnabled() const { return residualEnabled_; }

 private:
  /// C: the per-face MLP on centroid and normal, then WKS. (F, face_out + E)
  torch::Tensor faceFeatures(const MeshFeatures& mesh);

  ModelConfig config_;
  int64_t poseDim_;
  bool residualEnabled_ = true;
  // Layers shared by the parts: JacFC (f_P's and f_R's Jacobian code) and the
  // per-face MLP (f_P's and the beta-predictor's features).
  Mlp jacFC_{nullptr}, faceMlp_{nullptr};
  // The parts: each present only where the method (and model.beta_predictor) uses it.
  std::optional<PosingNetwork> posing_;
  std::optional<ResidualNetwork> residual_;
  std::optional<VertexOde> vertexOde_;
  std::optional<BetaPredictor> betaPredictor_;
};
TORCH_MODULE(TrjModel);

}  // namespace trj
