// trj experiment from the command line: a tiny experiment (a built-in dataset of
// three subjects at 508 faces, TRJ warm-started from NJF(M_t), a few dozen steps
// each) runs end to end and writes the results tables; a second run skips every
// step; config errors (in the experiment, dataset or train config, or a --set) give
// exit code 2 and one stderr line naming the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/meshes.hpp"
#include "support/run.hpp"
#include "support/tiny_configs.hpp"

using namespace trj::test;
namespace fs = std::filesystem;

namespace {

std::string writeJson(const fs::path& path, const nlohmann::json& j) {
  std::ofstream(path) << j.dump(2);
  return path.string();
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

nlohmann::json datasetConfig() {
  return {{"source", "builtin"},
          {"builtin",
           {{"faces", 500}, {"train_subjects", 2}, {"test_subjects", 1}, {"frames", 24}, {"categories", {"walk"}}}}};
}

// A complete experiment config in `dir`, with its dataset and train configs beside it.
nlohmann::json experimentConfig(const fs::path& dir) {
  return {{"out", (dir / "out").string()},
          {"dataset_config", writeJson(dir / "data.json", datasetConfig())},
          {"train_configs",
           {writeJson(dir / "trj.json", tinyTrainJson("trj", 24, 8)),
            writeJson(dir / "njf.json", tinyTrainJson("njf", 24, 8))}},
          {"names", {"TRJ (tiny)", "NJF (tiny)"}},
          {"warm_start", {"trj=njf"}},
          {"preview", false}};
}

}  // namespace

TEST(CliExperiment, RunsEndToEndWritesTheTablesAndSkipsWhatIsDone) {
  auto dir = tempDir("cli-experiment");
  const std::string config = writeJson(dir / "experiment.json", experimentConfig(dir));
  RunResult r = runTrj("-q --threads 1 experiment --config " + config, 1500);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const fs::path out = dir / "out";
  for (const char* f : {"metrics.md", "metrics.csv", "drift.md", "drift.csv"})
    EXPECT_TRUE(fs::exists(out / "results" / f)) << f;
  for (const char* run : {"trj", "njf"}) {
    EXPECT_TRUE(fs::exists(out / run / "checkpoints" / "best.pt")) << run;
    EXPECT_TRUE(fs::exists(out / run / "config.json")) << run << ": the resolved config is saved beside the checkpoint";
  }
  // The table on stdout and in metrics.md has one row per train config, named as asked.
  const std::string table = readText(out / "results" / "metrics.md");
  for (const char* row : {"TRJ (tiny)", "NJF (tiny)"}) {
    EXPECT_NE(table.find(row), std::string::npos) << row << " missing from:\n" << table;
    EXPECT_NE(r.out.find(row), std::string::npos) << row << " missing from stdout:\n" << r.out;
  }
  EXPECT_EQ(table.find("nan"), std::string::npos) << table;

  // Nothing changed: a second run trains nothing and writes the same table.
  r = runTrj("--threads 1 experiment --config " + config, 600);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (const char* step : {"dataset: done", "train trj: done", "train njf: done"})
    EXPECT_NE((r.out + r.err).find(step), std::string::npos) << step << " not reported in:\n" << r.out << r.err;
  EXPECT_EQ(readText(out / "results" / "metrics.md"), table);
}

TEST(CliExperiment, ConfigErrorsNameTheKeyAndExit2) {
  auto dir = tempDir("cli-experiment-bad");
  auto expectBad = [&](const nlohmann::json& experiment, const std::string& needle, const std::string& extra = "") {
    SCOPED_TRACE(needle);
    const std::string config = writeJson(dir / "experiment.json", experiment);
    // --log-level warn: the progress lines of work done before an error are not errors.
    RunResult r = runTrj("-q --log-level warn --threads 1 experiment --config " + config + " " + extra, 300);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.errLines(), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  };
  nlohmann::json j = experimentConfig(dir);
  j["train_config"] = j["train_configs"];
  expectBad(j, "unknown key 'train_config' (did you mean 'train_configs'?)");
  j = experimentConfig(dir);
  j["preview"] = "no";
  expectBad(j, "key 'preview'");
  j = experimentConfig(dir);
  j["names"] = {"only one"};
  expectBad(j, "key 'names' must have one name per train config");
  j = experimentConfig(dir);
  j["warm_start"] = {"trj=zz"};
  expectBad(j, "'zz' names no train config");
  expectBad(experimentConfig(dir), "unknown key 'per_categoryy'", "--set per_categoryy=true");

  // Keys of the configs the experiment names: the dataset's, then a train config's.
  nlohmann::json data = datasetConfig();
  data["builtin"]["facess"] = 500;
  writeJson(dir / "bad-data.json", data);
  j = experimentConfig(dir);
  j["dataset_config"] = (dir / "bad-data.json").string();
  expectBad(j, "unknown key 'builtin.facess'");
  nlohmann::json train = tinyTrainJson("njf", 2, 8);
  train["optim"] = {{"lrr", 1}};
  j = experimentConfig(dir);
  j["train_configs"][1] = writeJson(dir / "njf.json", train);
  expectBad(j, "unknown key 'optim.lrr' (did you mean 'optim.lr'?)");
}
