#include "trj/train/optimizer.hpp"

#include <cmath>

#include "trj/core/error.hpp"

namespace trj {

namespace {
// All parameters (or all their gradients) finite.
bool finiteTensors(TrjModel& model, bool gradients) {
  for (const auto& p : model->parameters()) {
    const torch::Tensor& t = gradients ? p.grad() : p;
    if (t.defined() && !torch::isfinite(t).all().item<bool>()) return false;
  }
  return true;
}
}  // namespace

std::vector<torch::Tensor> trainableParameters(TrjModel& model, const std::vector<std::string>& freeze) {
  std::vector<torch::Tensor> trained;
  std::vector<bool> used(freeze.size(), false);
  for (auto& item : model->named_parameters()) {
    bool frozen = false;
    for (size_t i = 0; i < freeze.size(); ++i)
      if (item.key().rfind(freeze[i], 0) == 0) frozen = used[i] = true;
    item.value().set_requires_grad(!frozen);
    if (!frozen) trained.push_back(item.value());
  }
  for (size_t i = 0; i < freeze.size(); ++i)
    if (!used[i]) throw InputError("train config", "key 'freeze': no parameter name starts with '" + freeze[i] + "'");
  if (trained.empty()) throw InputError("train config", "key 'freeze' leaves no parameter to train");
  return trained;
}

std::unique_ptr<torch::optim::Adam> makeOptimizer(std::vector<torch::Tensor> parameters, const OptimConfig& c) {
  return std::make_unique<torch::optim::Adam>(std::move(parameters),
                                              torch::optim::AdamOptions(c.lr).weight_decay(c.weight_decay));
}

double currentLr(torch::optim::Optimizer& opt) {
  return static_cast<torch::optim::AdamOptions&>(opt.param_groups()[0].options()).lr();
}

void setLr(torch::optim::Optimizer& opt, double lr) {
  for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
}

void scheduleStep(torch::optim::Optimizer& opt, const OptimConfig& c, int64_t step, int64_t totalSteps) {
  if (c.schedule == "cosine")
    setLr(opt, c.min_lr + (c.lr - c.min_lr) * 0.5 * (1 + std::cos(M_PI * double(step) / double(std::max<int64_t>(1, totalSteps)))));
}

void scheduleEpoch(torch::optim::Optimizer& opt, const OptimConfig& c, double meanVertex, double& plateauBest,
                   int& plateauBad) {
  if (c.schedule != "plateau") return;
  if (meanVertex < plateauBest) {
    plateauBest = meanVertex;
    plateauBad = 0;
  } else if (++plateauBad > c.plateau_patience) {
    setLr(opt, std::max(c.min_lr, currentLr(opt) * c.plateau_factor));
    plateauBad = 0;
  }
}

void optimizerStep(TrjModel& model, torch::optim::Optimizer& optimizer, const OptimConfig& c, const torch::Tensor& loss,
                   int64_t step, const std::string& sequence, const std::string& stopped) {
  loss.backward();
  if (!finiteTensors(model, true))
    throw RuntimeFailure("non-finite gradient at step " + std::to_string(step) + " (sequence " + sequence + ")" + stopped);
  if (c.grad_clip > 0) torch::nn::utils::clip_grad_norm_(model->parameters(), c.grad_clip);
  optimizer.step();
  if (!finiteTensors(model, false))
    throw RuntimeFailure("non-finite parameters after step " + std::to_string(step) + " (sequence " + sequence +
                         ", learning rate too high?)" + stopped);
}

}  // namespace trj
