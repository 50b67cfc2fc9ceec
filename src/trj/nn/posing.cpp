#include "trj/nn/posing.hpp"

#include "trj/nn/chunking.hpp"

namespace trj {

PosingNetwork::PosingNetwork(torch::nn::Module& owner, const ModelConfig& c, int64_t faceWidth, int64_t poseDim)
    : restAnchor_(c.rest_anchor) {
  net_ = owner.register_module("posing", Mlp(mlpWidths(c.jac_out + faceWidth + poseDim, c.posing_hidden, 9),
                                             c.output_init_gain));
  in_ = SplitInput(net_->first(), {c.jac_out, faceWidth, poseDim});
}

torch::Tensor PosingNetwork::fromFirstLayer(const MeshFeatures& mesh, const torch::Tensor& faceTerm,
                                            const torch::Tensor& poses) {
  torch::Tensor poseTerm = in_.part(2, poses);  // (W, h)
  torch::Tensor restDelta = restAnchor_ ? net_->forwardFromFirst(faceTerm) : torch::Tensor();  // (F, 9)
  return chunking::chunked(poseTerm, 0, chunking::framesPerChunk(mesh.numFaces()), [&](const torch::Tensor& p) {
    torch::Tensor delta = net_->forwardFromFirst(faceTerm.unsqueeze(0) + p.unsqueeze(1));
    return mesh.J0 + (restDelta.defined() ? delta - restDelta.unsqueeze(0) : delta);  // eq. 5: J^P = J0 + Delta
  });
}

}  // namespace trj
