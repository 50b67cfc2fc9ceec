// Training: overfitting, exact resume, non-finite guards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "support/datasets.hpp"
#include "support/errors.hpp"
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
// Every parameter of the latest checkpoints of runs a and b is equal, bit for bit.
void expectSameParameters(const std::filesystem::path& a, const std::filesystem::path& b, const std::string& what) {
  auto x = parameters((a / "checkpoints" / "latest.pt").string());
  auto y = parameters((b / "checkpoints" / "latest.pt").string());
  ASSERT_EQ(x.size(), y.size()) << what;
  for (size_t i = 0; i < x.size(); ++i) EXPECT_TRUE(torch::equal(x[i], y[i])) << what << ", parameter " << i;
}
// Trains `c` straight through in dir/straight, and in dir/resumed stopped after
// `stopAt` steps and resumed; expects the same parameters. Returns the resumed run.
TrainResult expectResumeMatchesStraight(const TrainConfig& c, int64_t stopAt, const std::filesystem::path& dir) {
  train(c, quiet((dir / "straight").string()));
  TrainConfig first = c;
  first.max_steps = stopAt;
  train(first, quiet((dir / "resumed").string()));
  TrainOptions again = quiet((dir / "resumed").string());
  again.resume = true;
  again.overwrite = false;
  TrainResult r = train(c, again);
  expectSameParameters(dir / "straight", dir / "resumed", "resumed after " + std::to_string(stopAt) + " steps");
  return r;
}
/// A test's folder (dir), a tiny dataset in it of one subject with `frames` frames
/// of each category, and the small config on it (c), with one thread.
struct Tiny {
  std::filesystem::path dir;
  TrainConfig c;
  Tiny(const std::string& name, const std::vector<std::string>& categories, int frames) : dir(tempDir(name)) {
    setThreadCount(1);
    c = smallTrainConfig(tinyDataset((dir / "data").string(), categories, frames, 1));
  }
};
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
  EXPECT_EQ(expectResumeMatchesStraight(c, 4, dir).steps, 9);
  // The metrics log has each step once.
  std::ifstream in(dir / "resumed" / "metrics.jsonl");
  int lines = 0;
  for (std::string l; std::getline(in, l);) ++lines;
  EXPECT_EQ(lines, 9);
}

// Deterministic training: the same config and seed give the same parameters, bit for
// bit, at a given thread count. What makes it so: every random draw (initialisation,
// window order, dropout) comes from generators seeded by the config's seed, and
// LibTorch's CPU kernels split work by the thread count alone, so a reduction adds in
// the same order on every run. A different thread count may round differently, which
// is why the shipped models name the thread count they were trained with.
TEST(Train, SameConfigSeedAndThreadsGiveTheSameParameters) {
  auto [dir, c] = Tiny("train-determinism", {"walk", "jump"}, 40);
  c.max_steps = 6;
  for (int threads : {1, 2}) {
    setThreadCount(threads);
    const std::string n = std::to_string(threads);
    train(c, quiet((dir / ("a" + n)).string()));
    train(c, quiet((dir / ("b" + n)).string()));
    expectSameParameters(dir / ("a" + n), dir / ("b" + n), n + " threads");
  }
  setThreadCount(1);
  // A different seed gives a different model.
  TrainConfig other = c;
  other.seed = c.seed + 1;
  train(other, quiet((dir / "seed").string()));
  auto a = parameters((dir / "a1" / "checkpoints" / "latest.pt").string());
  auto s = parameters((dir / "seed" / "checkpoints" / "latest.pt").string());
  EXPECT_FALSE(torch::equal(a[0], s[0]));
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
  try {
    train(c, o);
    ADD_FAILURE() << "an existing run was replaced without overwrite";
  } catch (const OutputExists& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "run").string() + ": run folder already holds a run"), std::string::npos)
        << e.what();
  }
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
  // rotation_6d and global_rotation_6d have the same size: the representation itself
  // must agree, or the posing network would read every pose wrong.
  TrainConfig local = smallTrainConfig(data);
  local.model.pose = "rotation_6d";
  local.max_steps = 1;
  train(local, quiet((dir / "local").string()));
  c.init_from = (dir / "local" / "checkpoints" / "latest.pt").string();
  c.model.pose = "global_rotation_6d";
  EXPECT_NE(inputErrorOf([&] { train(c, quiet((dir / "c").string())); }).find("model.pose"), std::string::npos)
      << "a warm start across pose representations";
}

// ---- the training switches of the residual study -------------------------------

TEST(Train, BpttStepsOncePerKWindowsAndResumesExactly) {
  // 40 frames in windows of 16: 3 windows a sequence, two sequences.
  auto [dir, c] = Tiny("train-bptt", {"walk", "jump"}, 40);
  c.epochs = 1;
  c.bptt_windows = 2;  // a step for windows 1-2, one for window 3: 2 a sequence
  TrainResult r = train(c, quiet((dir / "k2").string()));
  EXPECT_EQ(r.steps, 4);
  c.bptt_windows = 1;
  EXPECT_EQ(train(c, quiet((dir / "k1").string())).steps, 6);
  c.bptt_windows = 4;  // more than a sequence has: one step a sequence
  EXPECT_EQ(train(c, quiet((dir / "k4").string())).steps, 2);
  // A run stopped mid-epoch and resumed ends where the straight run does.
  c.bptt_windows = 2;
  c.epochs = 3;
  c.max_steps = 7;
  EXPECT_EQ(expectResumeMatchesStraight(c, 3, dir).steps, 7);
}

TEST(Train, BetaNoiseAndDropoutChangeTrainingAndStayDeterministic) {
  auto [dir, c] = Tiny("train-beta-noise", {"walk"}, 32);
  c.max_steps = 4;
  c.model.attention.dropout = 0;  // no other random draw: the betas alone can change the run
  train(c, quiet((dir / "plain").string()));
  auto plain = parameters((dir / "plain" / "checkpoints" / "latest.pt").string());
  for (std::string which : {"noise", "dropout"}) {
    TrainConfig n = c;
    if (which == "noise") n.beta_noise = 0.5;
    else n.beta_dropout = 0.9;
    train(n, quiet((dir / (which + "a")).string()));
    train(n, quiet((dir / (which + "b")).string()));
    expectSameParameters(dir / (which + "a"), dir / (which + "b"), which);
    auto a = parameters((dir / (which + "a") / "checkpoints" / "latest.pt").string());
    bool differs = false;
    for (size_t i = 0; i < a.size(); ++i) differs = differs || !torch::equal(a[i], plain[i]);
    EXPECT_TRUE(differs) << which << " changed nothing";
  }
}

TEST(Train, LrScaleSlowsTheNamedParametersAndRefusesWhatCannotApply) {
  Tiny t("train-lr-scale", {"walk"}, 32);
  const std::filesystem::path dir = t.dir;  // (not a structured binding: lambdas capture it)
  TrainConfig c = t.c;
  c.max_steps = 4;
  c.optim.schedule = "constant";
  // Staged training: both runs start from the same checkpoint; the staged one moves
  // f_P at a thousandth of the rate.
  TrainConfig first = c;
  first.max_steps = 1;
  train(first, quiet((dir / "init").string()));
  const std::string init = (dir / "init" / "checkpoints" / "latest.pt").string();
  TrainConfig full = c;
  full.init_from = init;
  train(full, quiet((dir / "full").string()));
  TrainConfig staged = full;
  staged.optim.lr_scale_prefixes = {"posing", "face_mlp"};
  staged.optim.lr_scale = 1e-3;
  train(staged, quiet((dir / "staged").string()));
  auto start = namedParameters(init);
  auto fast = namedParameters((dir / "full" / "checkpoints" / "latest.pt").string());
  auto slow = namedParameters((dir / "staged" / "checkpoints" / "latest.pt").string());
  auto moved = [&](const std::map<std::string, torch::Tensor>& m, const std::string& name) {
    return (m.at(name) - start.at(name)).abs().max().item<double>();
  };
  EXPECT_LT(moved(slow, "posing.linear0.weight"), 0.01 * moved(fast, "posing.linear0.weight"));
  EXPECT_GT(moved(slow, "residual.linear0.weight"), 0.1 * moved(fast, "residual.linear0.weight"));
  // A prefix that matches nothing, one that is also frozen, one that covers all.
  for (auto [prefixes, needle] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"no_such"}, "no_such"}, {{""}, "every parameter"}}) {
    TrainConfig bad = c;
    bad.optim.lr_scale_prefixes = prefixes;
    const std::string message = inputErrorOf([&] { train(bad, quiet((dir / "bad").string())); });
    EXPECT_NE(message.find(needle), std::string::npos) << "'" << message << "' lacks " << needle;
  }
  TrainConfig both = c;
  both.init_from = init;
  both.freeze = {"posing"};
  both.optim.lr_scale_prefixes = {"posing"};
  EXPECT_NE(inputErrorOf([&] { train(both, quiet((dir / "both").string())); }).find("both frozen"), std::string::npos);
}

// Validation (train.validation): the held-out loss is logged every `every` steps,
// best.pt is the model of the lowest one, patience stops the run, and training
// itself is the same as without validation.
TEST(Train, ValidationSelectsTheBestModelAndStopsEarlyWithoutChangingTraining) {
  setThreadCount(1);
  auto dir = tempDir("train-validation");
  MakeDatasetConfig d;
  d.out = (dir / "data").string();
  d.builtin.faces = 500;
  d.builtin.train_subjects = 1;
  d.builtin.test_subjects = 0;
  d.builtin.val_subjects = 1;
  d.builtin.categories = {"walk"};
  d.builtin.frames = 40;
  makeDataset(d, true, false);
  TrainConfig c = smallTrainConfig(d.out);
  c.model.method = Method::trj;
  c.max_steps = 12;
  c.log_every = 1;
  train(c, quiet((dir / "plain").string()));
  c.validation.every = 2;
  TrainResult r = train(c, quiet((dir / "validated").string()));
  EXPECT_EQ(r.steps, 12);
  expectSameParameters(dir / "plain", dir / "validated", "validation must not change training");

  std::vector<std::pair<int64_t, double>> records;
  std::ifstream in(dir / "validated" / "validation.jsonl");
  for (std::string l; std::getline(in, l);) {
    auto j = nlohmann::json::parse(l);
    records.push_back({j.at("step").get<int64_t>(), j.at("val_vertex").get<double>()});
  }
  ASSERT_EQ(records.size(), 6u);
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i].first, int64_t(2 * (i + 1)));
    EXPECT_TRUE(std::isfinite(records[i].second) && records[i].second > 0);
  }
  auto bestRecord = *std::min_element(records.begin(), records.end(),
                                      [](const auto& a, const auto& b) { return a.second < b.second; });
  EXPECT_EQ(loadCheckpoint((dir / "validated" / "checkpoints" / "best.pt").string()).meta.at("step"), bestRecord.first);

  // Patience 1: the run stops at the first validation without a new best (a learning
  // rate this high makes one come soon), and never before.
  c.optim.lr = 0.05;
  c.max_steps = 60;
  c.validation.patience = 1;
  TrainResult stopped = train(c, quiet((dir / "patient").string()));
  std::vector<double> v;
  std::ifstream in2(dir / "patient" / "validation.jsonl");
  for (std::string l; std::getline(in2, l);) v.push_back(nlohmann::json::parse(l).at("val_vertex").get<double>());
  ASSERT_FALSE(v.empty());
  ASSERT_TRUE(stopped.earlyStopped) << "no validation without a new best in 60 steps at lr 0.05";
  EXPECT_EQ(stopped.steps, int64_t(2 * v.size()));
  for (size_t i = 1; i + 1 < v.size(); ++i) EXPECT_LT(v[i], *std::min_element(v.begin(), v.begin() + i));
  EXPECT_GE(v.back(), *std::min_element(v.begin(), v.end() - 1));
}
