#include "trj/nn/posing.hpp"

#include "trj/core/error.hpp"
#include "trj/nn/fused.hpp"

namespace trj {

PosingNetwork::PosingNetwork(torch::nn::Module& owner, const ModelConfig& c, int64_t faceWidth, int64_t poseDim)
    : restAnchor_(c.rest_anchor) {
  net_ = owner.register_module("posing", Mlp(mlpWidths(c.jac_out + faceWidth + poseDim, c.posing_hidden, 9),
                                             c.output_init_gain));
  in_ = SplitInput(net_->first(), {c.jac_out, faceWidth, poseDim});
  if (c.posing_head == "bone_blend") {
    if (poseDim % 6 != 0)
      throw InputError("model config", "posing_head bone_blend needs 6 pose values per joint, the pose has " +
                                           std::to_string(poseDim));
    // Registered after "posing", only with bone_blend: a plain model's parameters,
    // their order and their initialisation stay what they were.
    blend_ = owner.register_module("posing_blend", Mlp(mlpWidths(c.jac_out + faceWidth, c.blend_hidden, poseDim / 6 + 1),
                                                       c.output_init_gain));
  }
}

torch::Tensor PosingNetwork::blendWeights(const torch::Tensor& jac, const torch::Tensor& face) {
  return torch::softmax(blend_->forward(torch::cat({jac, face}, -1)), -1);
}

namespace {

// Each joint's rotation relative to the root, (w, J, 3, 3), the root's I first, from
// global_rotation_6d features (w, 6(J-1)): the first two columns of G - I
// (body/pose_features.hpp), the third their cross product.
torch::Tensor rotationsFrom6d(const torch::Tensor& poses) {
  const int64_t w = poses.size(0), joints = poses.size(1) / 6;
  const torch::Tensor six = poses.view({w, joints, 2, 3});
  const torch::Tensor eye = torch::eye(3, poses.options());
  const torch::Tensor c0 = six.select(2, 0) + eye[0], c1 = six.select(2, 1) + eye[1];  // (w, joints, 3)
  const torch::Tensor G = torch::stack({c0, c1, torch::cross(c0, c1, -1)}, -1);        // columns: (w, joints, 3, 3)
  return torch::cat({eye.expand({w, 1, 3, 3}), G}, 1);
}

}  // namespace

torch::Tensor PosingNetwork::fromFirstLayer(const MeshFeatures& mesh, const torch::Tensor& faceTerm,
                                            const torch::Tensor& weights, const torch::Tensor& poses) {
  const int64_t F = mesh.numFaces();
  torch::Tensor restDelta = restAnchor_ ? net_->forwardFromFirst(faceTerm) : torch::Tensor();  // (F, 9)
  // The whole window at once: broadcastMlp goes through it block by block, so that
  // only the (W, F, 9) output is ever whole.
  torch::Tensor delta = net_->forwardFromBroadcast(faceTerm, in_.part(2, poses));  // (W, F, 9)
  if (restDelta.defined()) delta = delta - restDelta.unsqueeze(0);
  if (!weights.defined()) return mesh.J0 + delta;  // eq. 5: J^P = J0 + Delta
  // bone_blend: (sum_j w_fj G_j) J0_f per frame and face, J row-major (J[d][c] = dx_d / dp_c).
  const torch::Tensor G = rotationsFrom6d(poses);                                 // (W, J, 3, 3)
  const torch::Tensor M = torch::einsum("fj,wjab->wfab", {weights, G});           // (W, F, 3, 3)
  return torch::matmul(M, mesh.J0.view({F, 3, 3})).view({-1, F, 9}) + delta;
}

}  // namespace trj
