// trj study end to end on a tiny experiment: every cell and seed run, the step
// scale applied, the summary (table, CSV, plot) written, and a second run skipping
// every training.
#include <gtest/gtest.h>

#include <fstream>

#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/tiny_configs.hpp"
#include "trj/eval/study.hpp"
#include "trj/nn/runtime.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {
nlohmann::json readJson(const fs::path& path) { return nlohmann::json::parse(std::ifstream(path)); }
}  // namespace

TEST(Study, RunsEveryCellAndSeedAndSummarisesThem) {
  setThreadCount(1);
  auto dir = tempDir("study");
  writeJsonFile(dir / "data.json", tinyDatasetJson({"walk", "hop"}));
  writeJsonFile(dir / "njf.json", tinyTrainJson("njf", 2, 16));
  writeJsonFile(dir / "trj.json", tinyTrainJson("trj", 2, 16));
  writeJsonFile(dir / "experiment.json", {{"dataset_config", (dir / "data.json").string()},
                                      {"train_configs", {(dir / "njf.json").string(), (dir / "trj.json").string()}},
                                      {"warm_start", {"trj=njf"}}});
  nlohmann::json once = {{"name", "1x"}, {"x", 2}};
  nlohmann::json twice = {{"name", "2x"}, {"x", 4}, {"experiment_set", nlohmann::json::array({"step_scale=2"})}};
  nlohmann::json budget = {{"name", "budget"}, {"levels", nlohmann::json::array({once, twice})}};
  StudyConfig c = parseConfig<StudyConfig>({{"out", (dir / "study").string()},
                                            {"experiment", (dir / "experiment.json").string()},
                                            {"factors", nlohmann::json::array({budget})},
                                            {"seeds", {0, 1}},
                                            {"splits", {"train", "test"}},
                                            {"reference", "NJF(M_t)"},
                                            {"plot_factor", "budget"}},
                                           "study.json");
  StudyResult first = runStudy(c, "study.json", /*progress=*/false);
  ASSERT_EQ(first.rows.size(), 4u);  // 2 cells x 2 methods
  EXPECT_EQ(first.rows[0].levels, std::vector<std::string>{"1x"});
  EXPECT_EQ(first.rows[0].method, "NJF(M_t)");
  EXPECT_EQ(first.rows[3].levels, std::vector<std::string>{"2x"});
  EXPECT_EQ(first.rows[3].method, "TRJ");
  for (const auto& r : first.rows) {
    for (const std::string split : {"train", "test"}) {
      EXPECT_EQ(r.l2v.at(split).n, 2) << r.method << " " << split;
      for (double v : r.l2v.at(split).values) EXPECT_TRUE(v > 0 && v < 100) << v;
    }
  }
  // The seeds are the training seeds: one run folder each, trained with it.
  EXPECT_EQ(readJson(dir / "study" / "1x" / "seed1" / "njf" / "config.json")["seed"], 1);
  // step_scale doubled every run's steps in the 2x cell.
  EXPECT_EQ(readJson(dir / "study" / "1x" / "seed0" / "trj" / "done.json")["result"]["steps"], 2);
  EXPECT_EQ(readJson(dir / "study" / "2x" / "seed0" / "trj" / "done.json")["result"]["steps"], 4);
  // train and test tables of each experiment.
  EXPECT_TRUE(fs::exists(dir / "study" / "2x" / "seed1" / "results" / "metrics.md"));
  EXPECT_TRUE(fs::exists(dir / "study" / "2x" / "seed1" / "results-train" / "metrics.md"));
  for (const char* f : {"study.md", "study.csv", "study.png"}) EXPECT_TRUE(fs::exists(dir / "study" / f)) << f;
  EXPECT_NE(first.markdown.find("| budget | method | L2-V train | L2-V test | jitter test | L2-V test / NJF(M_t) |"),
            std::string::npos)
      << first.markdown;

  // Nothing changed: nothing trains again, and the summary is the same.
  const fs::path best = dir / "study" / "2x" / "seed1" / "trj" / "checkpoints" / "best.pt";
  const auto written = fs::last_write_time(best);
  StudyResult second = runStudy(c, "study.json", false);
  EXPECT_EQ(second.markdown, first.markdown);
  EXPECT_EQ(fs::last_write_time(best), written);
}
