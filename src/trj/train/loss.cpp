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

WindowLoss meanLoss(const std::vector<WindowLoss>& windows) {
  TRJ_ASSERT(!windows.empty(), "meanLoss of no window");
  if (windows.size() == 1) return windows.front();
  WindowLoss sum{windows[0].vertex.detach(), windows[0].jacobian.detach(), windows[0].beta.detach(), windows[0].total};
  for (size_t i = 1; i < windows.size(); ++i) {
    sum.vertex = sum.vertex + windows[i].vertex.detach();
    sum.jacobian = sum.jacobian + windows[i].jacobian.detach();
    sum.beta = sum.beta + windows[i].beta.detach();
    sum.total = sum.total + windows[i].total;
  }
  const double n = double(windows.size());
  return {sum.vertex / n, sum.jacobian / n, sum.beta / n, sum.total / n};
}

}  // namespace trj
