// trj's optimised forward pass against a plain one written here from the paper's
// equations and the model's named parameters, the way the authors' release and a
// plain PyTorch port compute it: every MLP on the concatenation of its inputs for
// every face and frame, f_R once per Euler step, attention as matrix products, no
// chunking, no in-place ReLU. The optimisations (first-layer splits, f_R batched
// over a window with Euler as a cumulative sum, chunked inference, in-place ReLU,
// attention as broadcast products, the MLPs block by block) must leave the vertices
// where the plain pass puts them: within 1e-5 of the mesh's size, over two
// windows (the carried state and A^R's tokens included), at inference and with the
// graph kept.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "support/meshes.hpp"
#include "trj/nn/model.hpp"
#include "trj/nn/poisson_layer.hpp"

using namespace trj;
using namespace trj::test;

namespace {

struct Plain {
  std::map<std::string, torch::Tensor> p;
  const ModelConfig& c;
  Plain(TrjModel& model, const ModelConfig& config) : c(config) {
    for (const auto& kv : model->named_parameters()) p[kv.key()] = kv.value();
  }
  torch::Tensor linear(const torch::Tensor& x, const std::string& name) {
    return torch::matmul(x, p.at(name + ".weight").t()) + p.at(name + ".bias");
  }
  torch::Tensor mlp(torch::Tensor x, const std::string& prefix, bool reluAtEnd) {
    int n = 0;
    while (p.count(prefix + ".linear" + std::to_string(n) + ".weight")) ++n;
    for (int i = 0; i < n; ++i) {
      x = linear(x, prefix + ".linear" + std::to_string(i));
      if (i + 1 < n || reluAtEnd) x = torch::relu(x);
    }
    return x;
  }
  static torch::Tensor encode(const torch::Tensor& x, int frequencies) {
    std::vector<torch::Tensor> parts{x};
    for (int k = 0; k < frequencies; ++k) {
      parts.push_back(torch::sin(x * (M_PI * std::pow(2.0, k))));
      parts.push_back(torch::cos(x * (M_PI * std::pow(2.0, k))));
    }
    return torch::cat(parts, -1);
  }
  // One post-norm encoder layer, the first token's output (eq. 10-11).
  torch::Tensor encoder(const torch::Tensor& seq, const torch::Tensor& times, const std::string& e) {
    const int64_t F = seq.size(0), W = seq.size(1), H = c.attention.heads, D = c.attention.head_dim;
    torch::Tensor tokens = seq + linear(encode(times.unsqueeze(-1), c.attention.time_frequencies), e + ".time");
    torch::Tensor first = tokens.select(1, 0);
    torch::Tensor q = linear(first, e + ".q").view({F, H, 1, D});
    torch::Tensor k = linear(tokens, e + ".k").view({F, W, H, D}).transpose(1, 2);
    torch::Tensor v = linear(tokens, e + ".v").view({F, W, H, D}).transpose(1, 2);
    torch::Tensor att = torch::softmax(torch::matmul(q, k.transpose(-1, -2)) / std::sqrt(double(D)), -1);
    torch::Tensor mixed = torch::matmul(att, v).reshape({F, H * D});
    torch::Tensor x = torch::layer_norm(first + linear(mixed, e + ".out"), {9}, p.at(e + ".norm1.weight"),
                                        p.at(e + ".norm1.bias"));
    return torch::layer_norm(x + linear(torch::relu(linear(x, e + ".ff1")), e + ".ff2"), {9}, p.at(e + ".norm2.weight"),
                             p.at(e + ".norm2.bias"));
  }
  // One window: X (W, V, 3); `residual` (F, 9) and `previous` (F, W, 9) carried.
  torch::Tensor window(const MeshFeatures& m, const torch::Tensor& poses, const torch::Tensor& betas, double dt,
                       torch::Tensor& residual, torch::Tensor& previous) {
    const int64_t W = poses.size(0), F = m.numFaces();
    const torch::Tensor jac = mlp(m.J0, "jac_fc", true);
    const torch::Tensor C = torch::cat({mlp(m.centroidNormal, "face_mlp", true), m.faceWks}, -1);
    // f_P on [JacFC(J0) | C | M_t] for every frame and face (eq. 5).
    torch::Tensor in = torch::cat({jac.unsqueeze(0).expand({W, F, jac.size(1)}), C.unsqueeze(0).expand({W, F, C.size(1)}),
                                   poses.unsqueeze(1).expand({W, F, poses.size(1)})},
                                  -1);
    torch::Tensor JP = m.J0 + mlp(in, "posing", false);  // (W, F, 9)
    torch::Tensor times = torch::arange(W, torch::kFloat) * float(dt);
    torch::Tensor EP = encoder(JP.transpose(0, 1), times, "encoder_p");
    torch::Tensor seqR = previous.defined() ? previous : m.J0.unsqueeze(1).expand({F, W, 9});
    torch::Tensor ER = encoder(seqR, torch::arange(seqR.size(1), torch::kFloat) * float(dt), "encoder_r");
    const torch::Tensor beta = mlp(encode(betas, c.beta_frequencies), "beta_fc.mlp", true);
    const torch::Tensor fixed = torch::cat({jac, mlp(EP, "jac_fc", true), mlp(ER, "jac_fc", true),
                                            beta.unsqueeze(0).expand({F, beta.size(0)})},
                                           -1);
    // f_R once per Euler step on [JacFC(J0) | JacFC(E^P) | JacFC(E^R) | BetaFC | t] (eq. 8-9).
    std::vector<torch::Tensor> JR;
    torch::Tensor state = residual;
    for (int64_t k = 0; k < W; ++k) {
      JR.push_back(state);
      torch::Tensor t = encode(torch::full({F, 1}, float(k * dt)), c.time_frequencies);
      state = state + float(dt) * mlp(torch::cat({fixed, t}, -1), "residual", false);
    }
    residual = state;
    torch::Tensor R = torch::stack(JR);  // (W, F, 9)
    previous = R.transpose(0, 1);
    return poissonSolve((JP + R).view({W, F, 3, 3}), m.solver);
  }
};

}  // namespace

TEST(ReferenceForward, OptimisedWindowsPutTheVerticesWhereThePlainPassDoes) {
  ModelConfig config;  // the release's widths
  config.window = 4;
  config.features.wks_eigenpairs = 12;
  config.features.wks_energies = 10;
  // More faces than an inference chunk of the attention (2,048) and than a block
  // of the MLPs (512 rows, nn/fused.hpp), so the chunked and blocked paths run.
  const Mesh mesh = jitter(icosphere(4), 0.01, 7);  // 5,120 faces
  MeshFeatures features = buildMeshFeatures(mesh, config, /*useCache=*/false);
  torch::manual_seed(3);
  TrjModel model(config, 12);
  model->eval();
  // Larger output gains than the initialisation's, so that f_P and f_R move the
  // mesh by a visible amount and a wrong term would show.
  {
    torch::NoGradGuard g;
    for (auto& kv : model->named_parameters())
      if (kv.key().find(".linear") != std::string::npos && kv.key().find("weight") != std::string::npos)
        kv.value().mul_(kv.key().rfind("residual", 0) == 0 ? 20.0 : 3.0);
  }
  const torch::Tensor poses = 0.5 * torch::randn({2 * config.window, 12}), betas = torch::randn({16});
  const double dt = 1.0 / 30, size = (mesh.V.colwise().maxCoeff() - mesh.V.colwise().minCoeff()).maxCoeff();
  Plain plain(model, config);
  const torch::Tensor rest = poissonSolve(features.J0.view({features.numFaces(), 3, 3}), features.solver);
  for (bool graph : {false, true}) {
    SCOPED_TRACE(graph ? "graph kept" : "inference");
    torch::AutoGradMode mode(graph);
    SequenceState s = model->startSequence(features);
    torch::Tensor residual = torch::zeros({features.numFaces(), 9}), previous;
    for (int w = 0; w < 2; ++w) {
      const torch::Tensor p = poses.narrow(0, w * config.window, config.window);
      const torch::Tensor mine = model->forwardWindow(features, p, betas, dt, s).X;
      const torch::Tensor ref = plain.window(features, p, betas, dt, residual, previous);
      const double moved = (ref - rest.unsqueeze(0)).abs().max().item<double>();
      EXPECT_GT(moved, 1e-3 * size) << "window " << w << ": the networks hardly moved the mesh";
      EXPECT_LE((mine - ref).abs().max().item<double>(), 1e-5 * size) << "window " << w;
      const double scale = std::max(1.0, residual.abs().max().item<double>());  // float32 sums in another order
      EXPECT_LE((s.residual - residual).abs().max().item<double>(), 1e-5 * scale) << "window " << w;
    }
  }
}
