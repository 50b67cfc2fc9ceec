// trj experiment from the command line: a tiny experiment (a built-in dataset of
// three subjects at 508 faces, TRJ warm-started from NJF(M_t), a few dozen steps
// each) runs end to end and writes the results tables; a second run skips every
// step; with jobs 2 the trainings run side by side in trj processes with the same
// results, their errors and SIGINT handled as one training's are; config errors (in the experiment, dataset or train config, or a --set) give
// exit code 2 and one stderr line naming the key.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>
#include <cmath>
#include <cstdlib>

#include "support/meshes.hpp"
#include "support/run.hpp"
#include "support/tiny_configs.hpp"
#include "trj/core/subprocess.hpp"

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

// The training loss of every logged step of a run's metrics.jsonl.
std::vector<double> losses(const fs::path& metrics) {
  std::vector<double> v;
  std::ifstream in(metrics);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) v.push_back(nlohmann::json::parse(line).at("loss").get<double>());
  return v;
}

// A CSV file's cells, row by row (no quoted commas in trj's tables).
std::vector<std::vector<std::string>> csvCells(const fs::path& csv) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(csv);
  for (std::string line; std::getline(in, line);) {
    rows.emplace_back();
    std::stringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) rows.back().push_back(cell);
  }
  return rows;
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
  for (const char* step : {"dataset: done", "train trj: done", "train njf: done", "eval test (all): done, skipped"})
    EXPECT_NE((r.out + r.err).find(step), std::string::npos) << step << " not reported in:\n" << r.out << r.err;
  EXPECT_EQ(readText(out / "results" / "metrics.md"), table);

  // A training to be done again whose result another one was warm-started from: the
  // experiment refuses before training anything, naming the run it would replace.
  fs::remove_all(out / "njf");
  r = runTrj("-q --log-level warn --threads 1 experiment --config " + config, 600);
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find((out / "trj").string() + ": holds 'train trj' finished from a warm start (njf)"), std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(out / "njf")) << "nothing is trained before the refusal";
  // With --overwrite both train again and are evaluated again.
  r = runTrj("--threads 1 experiment --overwrite --config " + config, 600);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ((r.out + r.err).find("eval test (all): done"), std::string::npos) << r.err;
  EXPECT_EQ(readText(out / "results" / "metrics.md"), table) << "the same training gives the same table";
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

// jobs 2 on 2 threads: both trainings of each category run as one-thread trj
// processes, the warm-started TRJ after its NJF(M_t); the tables are those of the
// same experiment run one training at a time on one thread, to the last digit.
TEST(CliExperiment, ParallelJobsGiveWhatOneAtATimeGivesOnOneThread) {
  auto dir = tempDir("cli-experiment-jobs");
  nlohmann::json j = experimentConfig(dir);
  j["per_category"] = true;
  j["dataset_config"] = writeJson(dir / "data2.json", tinyDatasetJson({"walk", "jump"}));
  j["out"] = (dir / "serial").string();
  const std::string serial = writeJson(dir / "serial.json", j);
  j["out"] = (dir / "parallel").string();
  j["jobs"] = 2;
  const std::string parallel = writeJson(dir / "parallel.json", j);
  RunResult a = runTrj("-q --threads 1 experiment --config " + serial, 1500);
  ASSERT_EQ(a.exitCode, 0) << a.err;
  RunResult b = runTrj("-q --threads 2 experiment --config " + parallel, 1500);
  ASSERT_EQ(b.exitCode, 0) << b.err;
  EXPECT_NE(b.err.find("training up to 2 runs at once, 1 thread each"), std::string::npos) << b.err;
  for (const char* run : {"njf-walk", "trj-walk", "njf-jump", "trj-jump"}) {
    EXPECT_EQ(losses(dir / "serial" / run / "metrics.jsonl"), losses(dir / "parallel" / run / "metrics.jsonl")) << run;
    EXPECT_TRUE(fs::exists(dir / "parallel" / run / "done.json")) << run;
    EXPECT_TRUE(fs::exists(dir / "parallel" / "jobs" / (std::string(run) + ".log"))) << run;
  }
  // The evaluation ran on 2 threads here, on 1 there: the same to float rounding.
  const std::vector<std::vector<std::string>> ta = csvCells(dir / "serial" / "results" / "metrics.csv"),
                                               tb = csvCells(dir / "parallel" / "results" / "metrics.csv");
  ASSERT_EQ(ta.size(), tb.size());
  for (size_t i = 0; i < ta.size(); ++i) {
    ASSERT_EQ(ta[i].size(), tb[i].size()) << i;
    for (size_t k = 0; k < ta[i].size(); ++k) {
      char* end = nullptr;
      const double x = std::strtod(ta[i][k].c_str(), &end);
      if (i == 0 || end == ta[i][k].c_str()) EXPECT_EQ(ta[i][k], tb[i][k]);
      else EXPECT_NEAR(x, std::stod(tb[i][k]), 1e-6 * (1 + std::abs(x))) << "row " << i << " column " << k;
    }
  }
  // TRJ started from its own category's NJF(M_t), as in the serial run.
  EXPECT_NE(readText(dir / "parallel" / "jobs" / "trj-jump.log").find("njf-jump/checkpoints/best.pt"), std::string::npos);
  // Done is done, whatever the jobs: nothing is trained again.
  RunResult c = runTrj("--threads 2 experiment --config " + parallel, 600);
  ASSERT_EQ(c.exitCode, 0) << c.err;
  EXPECT_NE(c.err.find("train trj-jump: done, skipped"), std::string::npos) << c.err;
}

// A training that fails in its own process: one stderr line with its exit code,
// naming the train config, the run and its log; the other run is stopped, not lost.
TEST(CliExperiment, AParallelTrainingsErrorNamesItsRunAndLog) {
  auto dir = tempDir("cli-experiment-jobs-bad");
  nlohmann::json j = experimentConfig(dir);
  nlohmann::json bad = tinyTrainJson("njf", 24, 8);
  bad["init_from"] = (dir / "missing.pt").string();
  j["train_configs"] = {writeJson(dir / "vertex_ode.json", tinyTrainJson("vertex_ode", 24, 8)),
                        writeJson(dir / "njf.json", bad)};
  j["names"] = nlohmann::json::array();
  j["warm_start"] = nlohmann::json::array();
  j["jobs"] = 2;
  const std::string config = writeJson(dir / "experiment.json", j);
  RunResult r = runTrj("-q --log-level warn --threads 2 experiment --config " + config, 600);
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  for (const std::string needle : {"njf.json (train njf, log ", "jobs/njf.log): ", "missing.pt: no such checkpoint"})
    EXPECT_NE(r.err.find(needle), std::string::npos) << needle << " not in: " << r.err;
}

// SIGINT to the experiment while two trainings run: both write their checkpoint
// and stop, the experiment exits 130, and running it again resumes them.
TEST(CliExperiment, InterruptedParallelTrainingsResume) {
  auto dir = tempDir("cli-experiment-jobs-int");
  nlohmann::json j = experimentConfig(dir);
  j["train_configs"] = {writeJson(dir / "vertex_ode.json", tinyTrainJson("vertex_ode", 4000, 8)),
                        writeJson(dir / "njf.json", tinyTrainJson("njf", 4000, 8))};
  j["names"] = nlohmann::json::array();
  j["warm_start"] = nlohmann::json::array();
  j["jobs"] = 2;
  const std::string config = writeJson(dir / "experiment.json", j);
  const fs::path log = dir / "experiment.log";
  const int pid = trj::startProcess({TRJ_BINARY, "-q", "--threads", "2", "experiment", "--config", config}, log.string());
  // Wait until both trainings have logged steps, then interrupt the experiment only.
  const fs::path out = dir / "out";
  auto stepping = [&](const char* run) { return fs::exists(out / run / "metrics.jsonl") && fs::file_size(out / run / "metrics.jsonl") > 0; };
  for (int i = 0; i < 600 && !(stepping("njf") && stepping("vertex_ode")); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(stepping("njf") && stepping("vertex_ode")) << readText(log);
  trj::signalProcess(pid, SIGINT);
  EXPECT_EQ(trj::waitProcess(pid), 130) << readText(log);
  EXPECT_NE(readText(log).find("interrupted while training; run the experiment again to resume"), std::string::npos)
      << readText(log);
  for (const char* run : {"njf", "vertex_ode"}) {
    EXPECT_TRUE(fs::exists(out / run / "checkpoints" / "latest.pt")) << run;
    EXPECT_FALSE(fs::exists(out / run / "done.json")) << run;
  }
  RunResult r = runTrj("--threads 2 experiment --config " + config, 900);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  for (const char* step : {"train njf: resuming", "train vertex_ode: resuming"})
    EXPECT_NE(r.err.find(step), std::string::npos) << step << " not in: " << r.err;
}
