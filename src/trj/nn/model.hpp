// The networks of Temporal Residual Jacobians and its two baselines as one
// module, chosen by ModelConfig::method (DESIGN.md sections 4 and 5):
//   trj         J_t = J^P_t + J^R_t, J^R Euler-integrated from f_R, X_t = Poisson(J_t)
//   njf         NJF(M_t): J_t = J^P_t, every frame independent
//   vertex_ode  X_t Euler-integrated from per-vertex velocities; no Jacobians, no solve
// Work runs window by window (32 frames by default); the state that crosses a
// window boundary is held in SequenceState.
#pragma once

#include <torch/torch.h>

#include "trj/config/model_config.hpp"
#include "trj/nn/attention.hpp"
#include "trj/nn/layers.hpp"
#include "trj/nn/mesh_features.hpp"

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
  bool usesJacobians() const { return config_.method != "vertex_ode"; }

  /// Ablation (trj only): with the residual off, forwardWindow returns J = J^P and
  /// its solve, the posing network of a TRJ model on its own. On by default.
  void setResidualEnabled(bool enabled) { residualEnabled_ = enabled; }
  bool residualEnabled() const { return residualEnabled_; }

 private:
  torch::Tensor faceFeatures(const MeshFeatures& mesh);                 // (F, face_out + E)
  torch::Tensor posingJacobians(const MeshFeatures& mesh, const torch::Tensor& poses);  // (W, F, 9)
  torch::Tensor timeFeatures(int64_t W, double dt) const;               // (W, enc)

  ModelConfig config_;
  int64_t poseDim_;
  bool residualEnabled_ = true;
  Mlp jacFC_{nullptr}, faceMlp_{nullptr}, posing_{nullptr}, residualNet_{nullptr};
  SplitInput posingIn_, residualIn_, vertexIn_;
  JacobianEncoder encP_{nullptr}, encR_{nullptr};
  BetaFC betaFC_{nullptr};
  Mlp betaFaces_{nullptr}, betaHead_{nullptr};
  Mlp vertexMlp_{nullptr}, vertexNet_{nullptr};
};
TORCH_MODULE(TrjModel);

}  // namespace trj
