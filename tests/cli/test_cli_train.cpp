// trj make-dataset and trj train from the command line: configs with errors
// give one line naming the key or path and exit code 2.
#include <gtest/gtest.h>

#include <fstream>

#include "support/meshes.hpp"
#include "support/run.hpp"

using namespace trj::test;

namespace {
std::string writeConfig(const std::filesystem::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return (dir / name).string();
}
}  // namespace

TEST(CliTrain, ConfigErrorsNameTheKeyAndExit2) {
  auto dir = tempDir("cli-train");
  auto expectBad = [&](const std::string& config, const std::string& needle, const std::string& extra = "") {
    RunResult r = runTrj("train --config " + config + " --out " + (dir / "run").string() + " " + extra, 120);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.errLines(), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  };
  expectBad(writeConfig(dir, "unknown.json", R"({"data": {"dataset": "x"}, "optim": {"lrr": 1}})"),
            "unknown key 'optim.lrr' (did you mean 'optim.lr'?)");
  expectBad(writeConfig(dir, "type.json", R"({"data": {"dataset": "x"}, "epochs": "many"})"),
            "key 'epochs': expected an integer");
  expectBad(writeConfig(dir, "missing.json", R"({"data": {"dataset": "/no/such/dataset"}})"),
            "/no/such/dataset: no such dataset folder");
  expectBad(writeConfig(dir, "range.json", R"({"data": {"dataset": "x"}, "model": {"window": 0}})"),
            "key 'model.window': value 0 is out of range");
  expectBad(writeConfig(dir, "choice.json", R"({"data": {"dataset": "x"}, "model": {"method": "tjr"}})"),
            "did you mean 'trj'?");
  expectBad(writeConfig(dir, "freeze.json", R"({"data": {"dataset": "x"}, "freeze": ["posing"]})"),
            "freeze.json: key 'freeze' would keep parameters at their random initialisation");
  expectBad(writeConfig(dir, "warm.json", R"({"data": {"dataset": "x"}, "init_from": "/no/such.pt"})"), "/no/such.pt");
  expectBad((dir / "nonexistent.json").string(), "nonexistent.json: no such file");
  expectBad(writeConfig(dir, "syntax.json", "{\"data\": {\"dataset\": \"x\"},, }"), "syntax.json:1:");
  expectBad(writeConfig(dir, "ok.json", R"({"data": {"dataset": "x"}})"), "unknown key 'optim.nope'", "--set optim.nope=1");
}

TEST(CliTrain, MakeDatasetThenTrainAFewSteps) {
  auto dir = tempDir("cli-train-ok");
  std::string ds = writeConfig(dir, "ds.json", R"({"builtin": {"faces": 500, "train_subjects": 1, "test_subjects": 1,
      "categories": ["walk"], "frames": 20}})");
  RunResult r = runTrj("-q make-dataset --config " + ds + " --out " + (dir / "data").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  // A second run refuses to overwrite the dataset.
  r = runTrj("-q make-dataset --config " + ds + " --out " + (dir / "data").string());
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("already holds a dataset"), std::string::npos) << r.err;
  r = runTrj("info " + (dir / "data").string());
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("dataset"), std::string::npos) << r.out;
  std::string tc = writeConfig(dir, "t.json", R"({"data": {"dataset": ")" + (dir / "data").string() + R"("},
      "model": {"posing_hidden": [32], "residual_hidden": [16], "window": 8,
                "features": {"face_mlp": [16], "face_out": 8, "wks_eigenpairs": 12, "wks_energies": 8}},
      "max_steps": 3, "wks_cache": false})");
  r = runTrj("-q --threads 1 train --config " + tc + " --out " + (dir / "run").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "checkpoints" / "latest.pt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "config.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "run" / "metrics.jsonl"));
  // The run folder is not overwritten by accident.
  r = runTrj("-q --threads 1 train --config " + tc + " --out " + (dir / "run").string());
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--resume"), std::string::npos) << r.err;
}
