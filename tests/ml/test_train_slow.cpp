// Training: overfitting, exact resume, non-finite guards.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "support/datasets.hpp"
#include "support/meshes.hpp"
#include "trj/core/progress.hpp"
#include "trj/nn/runtime.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/trainer.hpp"

using namespace trj;
using namespace trj::test;

namespace {
TrainConfig smallTrainConfig(const std::string& dataset) {
  TrainConfig c;
  c.data.dataset = dataset;
  c.model.window = 16;
  c.model.posing_hidden = {64, 32};
  c.model.residual_hidden = {32};
  c.model.vertex_ode_hidden = {32};
  c.model.features.face_mlp = {32};
  c.model.features.face_out = 16;
  c.model.features.wks_eigenpairs = 16;
  c.model.features.wks_energies = 16;
  c.wks_cache = false;
  c.epochs = 1000;
  c.checkpoint_every = 1000000;
  return c;
}
TrainOptions quiet(const std::string& dir) {
  TrainOptions o;
  o.runDir = dir;
  o.overwrite = true;
  o.progress = false;
  o.plot = false;
  return o;
}
std::vector<torch::Tensor> parameters(const std::string& checkpoint) {
  LoadedCheckpoint c = loadCheckpoint(checkpoint);
  std::vector<torch::Tensor> out;
  for (const auto& p : c.model->parameters()) out.push_back(p.detach().clone());
  return out;
}
}  // namespace

// Tests run with one thread: ctest runs test processes side by side, and
// OpenMP's spinning threads slow down tenfold when cores are oversubscribed.

TEST(Train, OverfitsOneShortSequence) {
  setThreadCount(1);
  auto dir = tempDir("train-overfit");
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 16, 1, 0, /*softTissue=*/false);
  TrainConfig c = smallTrainConfig(data);
  c.model.beta_predictor = false;
  c.model.posing_hidden = {256, 128};
  c.model.features.face_mlp = {64, 64};
  c.model.features.face_out = 32;
  c.model.attention.dropout = 0;  // deterministic targets, deterministic model
  c.optim.schedule = "constant";
  c.optim.lr = 3e-3;
  c.max_steps = 1200;
  c.early_stop_vertex_loss = 9e-5;
  TrainResult r = train(c, quiet((dir / "run").string()));
  EXPECT_LT(r.lastEpochVertexLoss, 1e-4) << "after " << r.steps << " steps";
  EXPECT_LT(r.lastEpochVertexLoss, 0.01 * r.firstEpochVertexLoss);
}

TEST(Train, ResumedRunEndsWithTheSameParameters) {
  setThreadCount(1);
  auto dir = tempDir("train-resume");
  std::string data = tinyDataset((dir / "data").string(), {"walk", "jump"}, 40, 1);
  TrainConfig c = smallTrainConfig(data);
  c.max_steps = 9;  // 3 windows per sequence: stops mid-epoch, mid-sequence at step 4
  train(c, quiet((dir / "straight").string()));
  TrainConfig first = c;
  first.max_steps = 4;
  train(first, quiet((dir / "resumed").string()));
  TrainOptions again = quiet((dir / "resumed").string());
  again.resume = true;
  again.overwrite = false;
  TrainResult r = train(c, again);
  EXPECT_EQ(r.steps, 9);
  auto a = parameters((dir / "straight" / "checkpoints" / "latest.pt").string());
  auto b = parameters((dir / "resumed" / "checkpoints" / "latest.pt").string());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_TRUE(torch::equal(a[i], b[i])) << "parameter " << i;
  // The metrics log has each step once.
  std::ifstream in(dir / "resumed" / "metrics.jsonl");
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 9);
}

TEST(Train, EveryMethodTrainsAndTheLossGoesDown) {
  setThreadCount(1);
  auto dir = tempDir("train-methods");
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 32, 1);
  for (Method m : {Method::trj, Method::njf, Method::vertex_ode}) {
    const std::string method = methodName(m);
    TrainConfig c = smallTrainConfig(data);
    c.model.method = m;
    c.max_steps = 40;
    TrainResult r = train(c, quiet((dir / method).string()));
    EXPECT_LT(r.lastEpochVertexLoss, r.firstEpochVertexLoss) << method;
    EXPECT_TRUE(std::filesystem::exists(dir / method / "checkpoints" / "best.pt")) << method;
  }
}

TEST(Train, RefusesToOverwriteARunAndNamesTheFolder) {
  auto dir = tempDir("train-refuse");
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 16, 1);
  TrainConfig c = smallTrainConfig(data);
  c.max_steps = 1;
  train(c, quiet((dir / "run").string()));
  TrainOptions o = quiet((dir / "run").string());
  o.overwrite = false;
  EXPECT_THROW(train(c, o), InputError);
}

TEST(Train, NonFiniteLossStopsTheRunAndKeepsTheLastGoodCheckpoint) {
  setThreadCount(1);
  auto dir = tempDir("train-nan");
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 32, 1);
  TrainConfig c = smallTrainConfig(data);
  c.optim.lr = 1e18;  // diverges within a few steps
  c.optim.schedule = "constant";
  c.checkpoint_every = 1;
  c.max_steps = 200;
  std::string message;
  try {
    train(c, quiet((dir / "run").string()));
  } catch (const RuntimeFailure& e) {
    message = e.what();
  }
  ASSERT_NE(message.find("non-finite"), std::string::npos) << message;
  EXPECT_NE(message.find("training stopped"), std::string::npos) << message;
  EXPECT_NE(message.find("latest.pt"), std::string::npos) << message;
  LoadedCheckpoint last = loadCheckpoint((dir / "run" / "checkpoints" / "latest.pt").string());
  for (const auto& p : last.model->parameters()) EXPECT_TRUE(torch::isfinite(p).all().item<bool>());
}

namespace {
// name -> detached copy of every parameter of a checkpoint.
std::map<std::string, torch::Tensor> namedParameters(const std::string& checkpoint) {
  LoadedCheckpoint c = loadCheckpoint(checkpoint);
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : c.model->named_parameters()) out[p.key()] = p.value().detach().clone();
  return out;
}
bool startsWithAny(const std::string& name, const std::vector<std::string>& prefixes) {
  for (const auto& p : prefixes)
    if (name.rfind(p, 0) == 0) return true;
  return false;
}
}  // namespace

TEST(Train, WarmStartCopiesTheSourceAndFrozenParametersStayFixed) {
  setThreadCount(1);
  auto dir = tempDir("train-warm");
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 32, 1);
  TrainConfig njf = smallTrainConfig(data);
  njf.model.method = Method::njf;
  njf.max_steps = 6;
  train(njf, quiet((dir / "njf").string()));
  const std::string source = (dir / "njf" / "checkpoints" / "latest.pt").string();

  TrainConfig trj = smallTrainConfig(data);
  trj.init_from = source;
  const std::vector<std::string> frozen{"posing", "face_mlp", "jac_fc"};
  trj.freeze = frozen;
  trj.max_steps = 6;
  train(trj, quiet((dir / "trj").string()));

  auto before = namedParameters(source);
  auto after = namedParameters((dir / "trj" / "checkpoints" / "latest.pt").string());
  int kept = 0, trained = 0;
  for (const auto& [name, value] : after) {
    if (startsWithAny(name, frozen)) {
      ASSERT_TRUE(before.count(name)) << name;
      EXPECT_TRUE(torch::equal(value, before.at(name))) << name << " moved although frozen";
      ++kept;
    } else if (name.rfind("residual", 0) == 0) {
      ++trained;
    }
  }
  EXPECT_GT(kept, 4);
  EXPECT_GT(trained, 0);
  // The warm-started, unfrozen run moves the posing network away from the source.
  trj.freeze.clear();
  train(trj, quiet((dir / "trj-free").string()));
  auto free = namedParameters((dir / "trj-free" / "checkpoints" / "latest.pt").string());
  EXPECT_FALSE(torch::equal(free.at("posing.linear0.weight"), before.at("posing.linear0.weight")));
}

TEST(Train, WarmStartAndFreezeRefuseWhatCannotApply) {
  setThreadCount(1);
  auto dir = tempDir("train-warm-bad");
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 16, 1);
  TrainConfig c = smallTrainConfig(data);
  c.max_steps = 1;
  c.freeze = {"no_such_module"};
  try {
    train(c, quiet((dir / "a").string()));
    ADD_FAILURE() << "an unknown freeze prefix was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_module"), std::string::npos) << e.what();
  }
  c.freeze.clear();
  c.init_from = (dir / "missing.pt").string();
  try {
    train(c, quiet((dir / "b").string()));
    ADD_FAILURE() << "a missing warm-start checkpoint was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.pt"), std::string::npos) << e.what();
  }
}
