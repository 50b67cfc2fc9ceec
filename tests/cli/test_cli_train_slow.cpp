// trj make-dataset and trj train from the command line, end to end: a dataset, a
// few training steps, and neither output overwritten by accident.
#include <gtest/gtest.h>

#include <fstream>

#include "support/meshes.hpp"
#include "support/files.hpp"
#include "support/run.hpp"

using namespace trj::test;

TEST(CliTrain, MakeDatasetThenTrainAFewSteps) {
  auto dir = tempDir("cli-train-ok");
  std::string ds = writeTextFile(dir / "ds.json", R"({"builtin": {"faces": 500, "train_subjects": 1, "test_subjects": 1,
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
  std::string tc = writeTextFile(dir / "t.json", R"({"data": {"dataset": ")" + (dir / "data").string() + R"("},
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
