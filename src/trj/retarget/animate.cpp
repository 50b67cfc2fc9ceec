#include "trj/retarget/animate.hpp"

#include "trj/core/error.hpp"
#include "trj/core/progress.hpp"

namespace trj {

void animate(TrjModel& model, const MeshFeatures& mesh, const torch::Tensor& poses, const torch::Tensor& betas,
             double dt, const std::function<void(int64_t, const Vertices&)>& sink, const std::string& label,
             bool progress) {
  torch::NoGradGuard noGrad;
  if (model->is_training()) model->eval();  // a read when already in eval mode: retarget's workers share the model
  const int64_t T = poses.size(0), W = model->config().window, V = mesh.numVertices();
  SequenceState state = model->startSequence(mesh);
  Progress bar(label.empty() ? "animate" : label, T, "frames", progress);
  Vertices X(V, 3);
  for (int64_t w0 = 0; w0 < T; w0 += W) {
    const int64_t n = std::min(W, T - w0);
    WindowOutput out = model->forwardWindow(mesh, poses.narrow(0, w0, n), betas, dt, state);
    torch::Tensor frames = out.X.to(torch::kDouble).contiguous();
    if (!torch::isfinite(frames).all().item<bool>())
      throw RuntimeFailure("the model produced a non-finite vertex in frames " + std::to_string(w0) + ".." +
                           std::to_string(w0 + n - 1) + " (nothing written for them)");
    for (int64_t k = 0; k < n; ++k) {
      std::copy(frames[k].data_ptr<double>(), frames[k].data_ptr<double>() + V * 3, X.data());
      sink(w0 + k, X);
    }
    bar.tick(n);
  }
}

}  // namespace trj
