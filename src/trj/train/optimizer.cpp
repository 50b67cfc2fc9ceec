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

TrainableParameters trainableParameters(TrjModel& model, const std::vector<std::string>& freeze, const OptimConfig& c) {
  TrainableParameters out;
  std::vector<bool> frozenUsed(freeze.size(), false), scaledUsed(c.lr_scale_prefixes.size(), false);
  auto matches = [](const std::string& name, const std::vector<std::string>& prefixes, std::vector<bool>& used) {
    bool any = false;
    for (size_t i = 0; i < prefixes.size(); ++i)
      if (name.rfind(prefixes[i], 0) == 0) any = used[i] = true;
    return any;
  };
  for (auto& item : model->named_parameters()) {
    const bool frozen = matches(item.key(), freeze, frozenUsed);
    const bool scaled = matches(item.key(), c.lr_scale_prefixes, scaledUsed);
    if (frozen && scaled)
      throw InputError("train config", "parameter '" + item.key() + "' is both frozen (key 'freeze') and scaled (key "
                                       "'optim.lr_scale_prefixes')");
    item.value().set_requires_grad(!frozen);
    if (!frozen) (scaled ? out.scaled : out.base).push_back(item.value());
  }
  for (size_t i = 0; i < freeze.size(); ++i)
    if (!frozenUsed[i]) throw InputError("train config", "key 'freeze': no parameter name starts with '" + freeze[i] + "'");
  for (size_t i = 0; i < c.lr_scale_prefixes.size(); ++i)
    if (!scaledUsed[i])
      throw InputError("train config",
                       "key 'optim.lr_scale_prefixes': no parameter name starts with '" + c.lr_scale_prefixes[i] + "'");
  if (out.base.empty() && out.scaled.empty()) throw InputError("train config", "key 'freeze' leaves no parameter to train");
  if (out.base.empty())
    throw InputError("train config", "key 'optim.lr_scale_prefixes' covers every parameter trained: set 'optim.lr' instead");
  return out;
}

std::unique_ptr<torch::optim::Adam> makeOptimizer(TrainableParameters parameters, const OptimConfig& c) {
  const auto options = torch::optim::AdamOptions(c.lr).weight_decay(c.weight_decay);
  if (parameters.scaled.empty()) return std::make_unique<torch::optim::Adam>(std::move(parameters.base), options);
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(std::move(parameters.base), std::make_unique<torch::optim::AdamOptions>(options));
  auto scaled = std::make_unique<torch::optim::AdamOptions>(options);
  scaled->lr(c.lr * c.lr_scale);
  groups.emplace_back(std::move(parameters.scaled), std::move(scaled));
  return std::make_unique<torch::optim::Adam>(std::move(groups), options);
}

double currentLr(torch::optim::Optimizer& opt) {
  return static_cast<torch::optim::AdamOptions&>(opt.param_groups()[0].options()).lr();
}

void setLr(torch::optim::Optimizer& opt, double lr, double scale) {
  auto& groups = opt.param_groups();
  for (size_t i = 0; i < groups.size(); ++i)
    static_cast<torch::optim::AdamOptions&>(groups[i].options()).lr(i == 0 ? lr : lr * scale);
}

void scheduleStep(torch::optim::Optimizer& opt, const OptimConfig& c, int64_t step, int64_t totalSteps) {
  if (c.schedule == "cosine")
    setLr(opt, c.min_lr + (c.lr - c.min_lr) * 0.5 * (1 + std::cos(M_PI * double(step) / double(std::max<int64_t>(1, totalSteps)))),
          c.lr_scale);
}

void scheduleEpoch(torch::optim::Optimizer& opt, const OptimConfig& c, double meanVertex, double& plateauBest,
                   int& plateauBad) {
  if (c.schedule != "plateau") return;
  if (meanVertex < plateauBest) {
    plateauBest = meanVertex;
    plateauBad = 0;
  } else if (++plateauBad > c.plateau_patience) {
    setLr(opt, std::max(c.min_lr, currentLr(opt) * c.plateau_factor), c.lr_scale);
    plateauBad = 0;
  }
}

void optimizerStep(TrjModel& model, torch::optim::Optimizer& optimizer, const OptimConfig& c, const torch::Tensor& loss,
                   int64_t step, const std::string& sequence, const std::string& stopped) {
  loss.backward();
  applyGradients(model, optimizer, c, step, sequence, stopped);
}

void applyGradients(TrjModel& model, torch::optim::Optimizer& optimizer, const OptimConfig& c, int64_t step,
                    const std::string& sequence, const std::string& stopped) {
  if (!finiteTensors(model, true))
    throw RuntimeFailure("non-finite gradient at step " + std::to_string(step) + " (sequence " + sequence + ")" + stopped);
  if (c.grad_clip > 0) torch::nn::utils::clip_grad_norm_(model->parameters(), c.grad_clip);
  optimizer.step();
  if (!finiteTensors(model, false))
    throw RuntimeFailure("non-finite parameters after step " + std::to_string(step) + " (sequence " + sequence +
                         ", learning rate too high?)" + stopped);
}

}  // namespace trj
