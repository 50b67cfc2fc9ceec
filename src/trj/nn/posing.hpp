// f_P, the posing network of NJF(M_t) and TRJ (paper eq. 4-5; docs/method.md
// section 4): per face and frame,
//   Delta J^P_t = f_P(J0, M_t, C),   J^P_t = J0 + Delta J^P_t,
// from the rest Jacobian J0 (through JacFC), the frame's joint angles M_t and the
// face's features C (the per-face MLP on centroid and normal, plus WKS). Every
// frame is independent of the others. With posing_head "bone_blend" (a departure,
// config/model_config.hpp), J0 in eq. 5 becomes (sum_j w_j G_j) J0: each face's
// learned blend of the joints' rotations applied to its rest Jacobian.
#pragma once

#include <torch/torch.h>

#include "trj/config/model_config.hpp"
#include "trj/nn/layers.hpp"
#include "trj/nn/mesh_features.hpp"

namespace trj {

class PosingNetwork {
 public:
  /// Registers f_P's layers in `owner` as "posing" (the name checkpoints and
  /// `freeze` lists use). faceWidth: width of C; poseDim: numbers per frame of M_t.
  PosingNetwork(torch::nn::Module& owner, const ModelConfig& config, int64_t faceWidth, int64_t poseDim);

  /// J^P of one window, (W, F, 9). poses: (W, poseDim); jacFC: the JacFC shared
  /// with f_R; faceFeatures(): C, (F, faceWidth), computed here (once per call).
  /// With `rest_anchor`, f_P's output at the rest pose (whose pose input is zero in
  /// every representation) is subtracted, so the rest pose gives J0 exactly.
  template <typename FaceFeatures>
  torch::Tensor forward(const MeshFeatures& mesh, const torch::Tensor& poses, Mlp& jacFC,
                        const FaceFeatures& faceFeatures) {
    const torch::Tensor jac = jacFC->forward(mesh.J0), face = faceFeatures();  // (F, jac_out), (F, faceWidth)
    // f_P's first layer, split: the per-face part once per call, the pose part per frame.
    const torch::Tensor faceTerm = in_.part(0, jac) + in_.part(1, face) + in_.bias();
    return fromFirstLayer(mesh, faceTerm, blend_ ? blendWeights(jac, face) : torch::Tensor(), poses);
  }

 private:
  /// bone_blend's weights, (F, J): a softmax over the joints (the root first) per face.
  torch::Tensor blendWeights(const torch::Tensor& jac, const torch::Tensor& face);
  /// faceTerm: (F, h) the per-face part of the first layer's pre-activation;
  /// weights: (F, J) with bone_blend, else undefined.
  torch::Tensor fromFirstLayer(const MeshFeatures& mesh, const torch::Tensor& faceTerm, const torch::Tensor& weights,
                               const torch::Tensor& poses);

  Mlp net_{nullptr};
  Mlp blend_{nullptr};  ///< bone_blend's weight MLP, [JacFC(J0) | C] -> J logits
  SplitInput in_;
  bool restAnchor_ = false;
};

}  // namespace trj
