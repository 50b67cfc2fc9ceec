#include "trj/config/train_config.hpp"

namespace trj {

void DataConfig::visit(ConfigVisitor& v) {
  v.field("dataset", dataset, "dataset folder (trj make-dataset)");
  v.field("split", split, "split to train on");
  v.field("categories", categories, "motion categories to use (empty: all)");
  v.field("max_sequences", max_sequences, "use at most this many sequences (0: all)", nonNegative());
}

void OptimConfig::visit(ConfigVisitor& v) {
  v.field("lr", lr, "Adam learning rate", positive());
  v.field("weight_decay", weight_decay, "Adam weight decay", nonNegative());
  v.field("schedule", schedule, "learning-rate schedule", {"plateau", "constant", "cosine"});
  v.field("plateau_factor", plateau_factor, "lr factor on a plateau", Range{0.0, 1.0, true});
  v.field("plateau_patience", plateau_patience, "epochs without improvement before a drop", nonNegative());
  v.field("min_lr", min_lr, "lower bound of the lr", nonNegative());
  v.field("grad_clip", grad_clip, "max gradient norm (0: off)", nonNegative());
  v.field("lr_scale_prefixes", lr_scale_prefixes, "parameter-name prefixes trained at lr_scale times the rate");
  v.field("lr_scale", lr_scale, "rate factor for lr_scale_prefixes", positive());
}

void LossConfig::visit(ConfigVisitor& v) {
  v.field("alpha", alpha, "weight of the Jacobian loss", nonNegative());
  v.field("beta_weight", beta_weight, "weight of the beta-predictor loss", nonNegative());
}

void ValidationConfig::visit(ConfigVisitor& v) {
  v.field("every", every, "steps between validations (0: off)", nonNegative());
  v.field("split", split, "held-out split validated on");
  v.field("patience", patience, "validations without a new best before stopping (0: never)", nonNegative());
  v.field("max_sequences", max_sequences, "validate on at most this many sequences (0: all)", nonNegative());
}

void DistributedConfig::visit(ConfigVisitor& v) {
  v.field("timeout_seconds", timeout_seconds, "seconds a rank waits for the others before it stops", Range{1, 86400});
  v.field("bucket_mib", bucket_mib, "MiB of gradients per all-reduce call", Range{0.001, 4096});
}

void TrainConfig::visit(ConfigVisitor& v) {
  v.section("data", data);
  v.section("model", model);
  v.section("optim", optim);
  v.section("loss", loss);
  v.field("epochs", epochs, "passes over the training sequences", Range{1, 1e9});
  v.field("max_steps", max_steps, "stop after this many steps (0: no limit)", nonNegative());
  v.field("early_stop_vertex_loss", early_stop_vertex_loss, "stop when an epoch's mean vertex loss is below this", nonNegative());
  v.section("validation", validation);
  v.field("seed", seed, "random seed", nonNegative());
  v.field("checkpoint_every", checkpoint_every, "steps between checkpoints", Range{1, 1e12});
  v.field("log_every", log_every, "steps between metrics-log lines", Range{1, 1e12});
  v.field("bptt_windows", bptt_windows, "windows between cuts of the carried state (one step each)", Range{1, 64});
  v.field("batch_sequences", batch_sequences, "sequences trained side by side in one step (the global batch)", Range{1, 4096});
  v.section("distributed", distributed);
  v.field("beta_noise", beta_noise, "std of Gaussian noise on the betas in training", nonNegative());
  v.field("beta_dropout", beta_dropout, "probability of zeroed betas for a training window", unitInterval());
  v.field("wks_cache", wks_cache, "cache WKS on disk");
  v.field("freeze", freeze, "parameter-name prefixes kept fixed");
  v.field("init_from", init_from, "checkpoint whose matching parameters initialise the model (warm start)");
  if (v.reading() && !freeze.empty() && init_from.empty())
    throw InputError(v.origin(), "key 'freeze' would keep parameters at their random initialisation: set 'init_from' "
                                 "to the checkpoint they come from (or --set freeze=[])");
  if (v.reading() && validation.every > 0 && validation.split == data.split)
    throw InputError(v.origin(), "key 'validation.split': '" + validation.split +
                                     "' is the split the model trains on; validate on held-out bodies (val)");
  if (v.reading() && data.dataset.empty())
    throw InputError(v.origin(), "key 'data.dataset' is required (a folder written by trj make-dataset)");
}

TrainConfig loadTrainConfig(const std::string& path, const std::vector<std::string>& overrides) {
  nlohmann::json j = readJsonFile(path);
  for (const auto& o : overrides) applyOverride(j, o);
  return parseConfig<TrainConfig>(j, path);
}

}  // namespace trj
