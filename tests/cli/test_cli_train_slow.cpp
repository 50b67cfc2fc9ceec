// trj make-dataset and trj train from the command line, end to end: a dataset, a
// few training steps, and neither output overwritten by accident.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "support/meshes.hpp"
#include "support/files.hpp"
#include "support/run.hpp"

using namespace trj::test;

namespace {
// `trj make-dataset` of the built-in walk at 500 faces into dir/data (1 test body).
std::string makeWalkDataset(const std::filesystem::path& dir, int trainSubjects, int frames) {
  std::string ds = writeTextFile(dir / "ds.json", R"({"builtin": {"faces": 500, "train_subjects": )" +
                                                      std::to_string(trainSubjects) + R"(, "test_subjects": 1,
      "categories": ["walk"], "frames": )" + std::to_string(frames) + "}}");
  RunResult r = runTrj("-q make-dataset --config " + ds + " --out " + (dir / "data").string());
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return ds;
}
}  // namespace

TEST(CliTrain, MakeDatasetThenTrainAFewSteps) {
  auto dir = tempDir("cli-train-ok");
  const std::string ds = makeWalkDataset(dir, 1, 20);
  // A second run refuses to overwrite the dataset.
  RunResult r = runTrj("-q make-dataset --config " + ds + " --out " + (dir / "data").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("already holds a dataset"), std::string::npos) << r.err;
  r = runTrj("info " + (dir / "data").string());
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("dataset"), std::string::npos) << r.out;
  std::string tc = writeTextFile(dir / "t.json", R"({"data": {"dataset": ")" + (dir / "data").string() + R"("},
      "model": {"posing_hidden": [32], "residual_hidden": [16], "window": 8,
                "features": {"face_mlp": [16], "face_out": 8, "wks_eigenpairs": 12, "wks_energies": 8}},
      "max_steps": 3, "wks_cache": false})");
  r = runTrj("-q --threads 1 train --config " + tc + " --out " + (dir / "run").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "checkpoints" / "latest.pt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "config.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "metrics.jsonl"));
  // One step, less than an epoch: the summary gives that step's windows, not a
  // "first epoch 0, last 0" for epochs that never completed.
  r = runTrj("--threads 1 train --config " + tc + " --set max_steps=1 --out " + (dir / "one").string() +
             " --result " + (dir / "one.json").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE((r.out + r.err).find("over the 1 window of epoch 1 (unfinished)"), std::string::npos) << r.out << r.err;
  EXPECT_EQ((r.out + r.err).find("epoch 0"), std::string::npos) << r.out << r.err;
  const nlohmann::json one = nlohmann::json::parse(std::ifstream(dir / "one.json"));
  EXPECT_EQ(one.at("epochs"), 0);
  EXPECT_EQ(one.at("partial_epoch_windows"), 1);
  EXPECT_GT(one.at("partial_epoch_vertex_loss").get<double>(), 0.0);
  // The run folder is not overwritten by accident.
  r = runTrj("-q --threads 1 train --config " + tc + " --out " + (dir / "run").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
}

// Deterministic training across processes: two `trj train` runs of the same TRJ
// config and seed, each its own process on two threads, log the same losses to the
// last bit at every step (only the wall-clock field differs). In one process the
// same holds (tests/ml/test_train_slow.cpp); here nothing is shared but the files.
TEST(CliTrain, TwoProcessesTrainTheSameNumbers) {
  auto dir = tempDir("cli-train-determinism");
  makeWalkDataset(dir, 2, 40);
  std::string tc = writeTextFile(dir / "t.json", R"({"data": {"dataset": ")" + (dir / "data").string() + R"("},
      "model": {"method": "trj", "posing_hidden": [32, 16], "residual_hidden": [16], "window": 8,
                "features": {"face_mlp": [16], "face_out": 8, "wks_eigenpairs": 12, "wks_energies": 8}},
      "beta_noise": 0.3, "max_steps": 12, "log_every": 1, "seed": 5, "wks_cache": false})");
  auto losses = [&](const std::string& run) {
    RunResult t = runTrj("-q --threads 2 train --config " + tc + " --out " + (dir / run).string());
    EXPECT_EQ(t.exitCode, 0) << t.err;
    std::vector<nlohmann::json> records;
    std::ifstream in(dir / run / "metrics.jsonl");
    for (std::string line; std::getline(in, line);) {
      nlohmann::json j = nlohmann::json::parse(line);
      j.erase("time");
      records.push_back(j);
    }
    return records;
  };
  const std::vector<nlohmann::json> a = losses("a"), b = losses("b");
  ASSERT_EQ(a.size(), 12u);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "step " << i + 1;
}
