#include "trj/train/loss.hpp"

#include "trj/core/error.hpp"

namespace trj {

WindowLoss windowLoss(TrjModel& model, const Window& w, const WindowOutput& out, const TrainConfig& cfg) {
  const PreparedSequence& seq = *w.sequence;
  WindowLoss l;
  l.vertex = (out.X - seq.vertices.narrow(0, w.first, w.frames)).pow(2).sum(-1).mean();
  l.total = l.vertex;
  l.jacobian = torch::zeros({});
  l.beta = torch::zeros({});
  if (model->usesJacobians()) {
    l.jacobian = (out.J - seq.jacobians.narrow(0, w.first, w.frames)).pow(2).sum(-1).mean();
    l.total = l.total + cfg.loss.alpha * l.jacobian;  // eq. 13
  }
  if (cfg.model.beta_predictor && cfg.loss.beta_weight > 0) {
    l.beta = (model->predictBetas(*w.mesh) - fitLastDim(seq.betas, cfg.model.beta_dims)).pow(2).mean();
    l.total = l.total + cfg.loss.beta_weight * l.beta;
  }
  return l;
}

}  // namespace trj
