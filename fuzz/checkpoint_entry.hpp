// The checkpoint harness's entry point. Apart from entry_points.hpp because it needs
// LibTorch, which the regression test of the normal build must not (the kept
// checkpoint inputs, tests/data/fuzz/checkpoint/, are replayed by scripts/fuzz.sh as
// one of this harness's corpora instead).
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>

#include "entry_points.hpp"
#include "support/tiny_configs.hpp"
#include "trj/train/checkpoint.hpp"

namespace trj::fuzz {

/// loadCheckpoint on the input written as a file, with an Adam optimizer to restore
/// (so the optimizer state is read too). Contract: a model with the pose size and
/// config the meta record gives. LibTorch's own deserializer (torch::load of the zip
/// archive and its pickles) is Debian's compiled library: not instrumented, so only
/// crashes and the sanitizers' interceptors show its faults (docs/fuzzing.md).
inline bool checkpoint(const std::string& input) {
  const std::string path = writeScratch("input.pt", input);
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  const auto c = attempt([&] {
    return loadCheckpoint(path, [&](TrjModel& model) {
      optimizer = std::make_unique<torch::optim::Adam>(model->parameters());
      return optimizer.get();
    });
  });
  if (!c) return false;
  expect(!c->model.is_empty(), "loadCheckpoint: no model");
  expect(c->model->poseDim() == c->poseDim, "loadCheckpoint: the model's pose size differs from the meta record's");
  return true;
}

/// The train config of the checkpoints the harnesses start from: the tests' tiny
/// config for `method` (tests/support/tiny_configs.hpp) with every width 4.
inline nlohmann::json tinyCheckpointConfig(const std::string& method) {
  nlohmann::json j = test::tinyTrainJson(method, 3, 4);
  j["data"]["dataset"] = "data/fuzz";
  nlohmann::json& m = j["model"];
  m["posing_hidden"] = m["residual_hidden"] = m["vertex_ode_hidden"] = {4};
  m["jac_hidden"] = m["jac_out"] = m["beta_hidden"] = m["beta_out"] = 4;
  m["features"]["face_mlp"] = {4};
  m["features"]["face_out"] = 4;
  m["attention"] = {{"heads", 1}, {"head_dim", 4}, {"feedforward", 4}};
  return j;
}

/// The meta record training writes for a model of `config` (pose size 9: 3 joints).
inline nlohmann::json tinyCheckpointMeta(const TrainConfig& config) {
  return {{"format", "trj-checkpoint"}, {"version", 1}, {"config", configToJson(config)}, {"pose_dim", 9}, {"step", 3}};
}

/// loadCheckpoint of a checkpoint whose meta record is the input (any text, where
/// training writes JSON), beside the parameters of the tiny NJF(M_t) model
/// (tinyCheckpointConfig). LibTorch reads only archives it wrote itself here, so
/// what is under test is trj's reading of the meta record: the stored config, the
/// pose size, and a model built from them that may not match the parameters.
inline bool checkpointMeta(const std::string& input) {
  static TrjModel model = [] {
    const TrainConfig cfg = parseConfig<TrainConfig>(tinyCheckpointConfig("njf"), "tiny njf");
    return TrjModel(cfg.model, 9);
  }();
  torch::serialize::OutputArchive archive, modelArchive;
  model->save(modelArchive);
  archive.write("model", modelArchive);
  archive.write("meta", c10::IValue(input));
  const std::string path = (scratch() / "meta.pt").string();
  archive.save_to(path);
  const auto c = attempt([&] { return loadCheckpoint(path); });
  if (!c) return false;
  expect(!c->model.is_empty() && c->model->poseDim() == c->poseDim, "loadCheckpoint: model and meta differ");
  return true;
}

}  // namespace trj::fuzz
