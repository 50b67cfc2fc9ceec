#include "trj/train/validation.hpp"

#include <algorithm>
#include <mutex>

namespace trj {

double validationLoss(TrjModel& model, const PreparedData& data, int window) {
  const ValidationSums s = validationSums(model, data, window, 0, 1);
  return s.windows ? s.sum / double(s.windows) : 0.0;
}

ValidationSums validationSums(TrjModel& model, const PreparedData& data, int window, int part, int parts) {
  torch::NoGradGuard noGrad;
  // Whatever the model draws (attention dropout kept at inference) is given back,
  // so that the training that follows is the one without validation.
  auto generator = at::detail::getDefaultCPUGenerator();
  torch::Tensor rng;
  {
    std::lock_guard<std::mutex> lock(generator.mutex());
    rng = generator.get_state();
  }
  const bool wasTraining = model->is_training();
  model->eval();
  double sum = 0;
  int64_t windows = 0;
  for (size_t i = size_t(part); i < data.sequences.size(); i += size_t(parts)) {
    const PreparedSequence& s = data.sequences[i];
    const MeshFeatures& mesh = data.meshes[size_t(s.mesh)];
    SequenceState state = model->startSequence(mesh);
    for (int64_t first = 0; first < s.frames(); first += window) {
      const int64_t frames = std::min<int64_t>(window, s.frames() - first);
      WindowOutput out = model->forwardWindow(mesh, s.poses.narrow(0, first, frames), s.betas, s.dt, state);
      sum += (out.X - s.vertices.narrow(0, first, frames)).pow(2).sum(-1).mean().item<double>();
      ++windows;
    }
  }
  if (wasTraining) model->train();
  {
    std::lock_guard<std::mutex> lock(generator.mutex());
    generator.set_state(rng);
  }
  return {sum, windows};
}

}  // namespace trj
