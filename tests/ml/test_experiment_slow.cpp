// trj experiment end to end on a tiny dataset: the table, the warm start, and
// re-running skipping what is done and redoing what changed.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "support/errors.hpp"
#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/tiny_configs.hpp"
#include "trj/eval/experiment.hpp"
#include "trj/nn/runtime.hpp"
#include "trj/train/checkpoint.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

bool contains(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }
}  // namespace

TEST(Experiment, TrainsSourcesFirstWritesTheTableAndSkipsWhatIsDone) {
  setThreadCount(1);
  auto dir = tempDir("experiment");
  writeJsonFile(dir / "data.json", tinyDatasetJson({"walk"}));
  writeJsonFile(dir / "trj.json", test::tinyTrainJson("trj", 3, 16));
  writeJsonFile(dir / "njf.json", test::tinyTrainJson("njf", 3, 16));
  ExperimentConfig c;
  c.out = (dir / "out").string();
  c.dataset_config = (dir / "data.json").string();
  // TRJ is listed first but starts from NJF, so NJF trains first.
  c.train_configs = {(dir / "trj.json").string(), (dir / "njf.json").string()};
  c.warm_start = {"trj=njf"};
  c.preview = false;

  ExperimentResult first = runExperiment(c, "test", /*progress=*/false);
  EXPECT_TRUE(first.skipped.empty());
  ASSERT_EQ(first.eval.results.size(), 2u);
  EXPECT_EQ(first.eval.results[0].method, "TRJ");  // rows in the configs' order
  EXPECT_EQ(first.eval.results[1].method, "NJF(M_t)");
  EXPECT_TRUE(fs::exists(dir / "out" / "results" / "metrics.md"));
  LoadedCheckpoint trj = loadCheckpoint((dir / "out" / "trj" / "checkpoints" / "best.pt").string());
  EXPECT_EQ(trj.config.init_from, (dir / "out" / "njf" / "checkpoints" / "best.pt").string());

  // Nothing changed: everything is skipped and the table is the same.
  ExperimentResult second = runExperiment(c, "test", false);
  EXPECT_TRUE(contains(second.skipped, "dataset"));
  EXPECT_TRUE(contains(second.skipped, "train trj"));
  EXPECT_TRUE(contains(second.skipped, "train njf"));
  EXPECT_EQ(second.eval.markdown, first.eval.markdown);
  EXPECT_TRUE(contains(second.skipped, "eval test " + (dir / "out" / "results" / "all").string()))
      << "the evaluation's results are read back from its marker";
  EXPECT_EQ(second.eval.results.size(), first.eval.results.size());

  // Runs finished by an older trj, whose configs lack a key added since (it takes its
  // default), are still done: a new switch, off by default, retrains nothing.
  // (TRJ's marker holds NJF's, its warm start's, as that trj wrote it.)
  nlohmann::json olderNjf;
  for (std::string run : {"njf", "trj"}) {
    const fs::path marker = dir / "out" / run / "done.json";
    std::ifstream in(marker);
    nlohmann::json j = nlohmann::json::parse(in);
    in.close();
    ASSERT_TRUE(j["settings"]["config"].erase("bptt_windows")) << run;
    ASSERT_TRUE(j["settings"]["config"]["model"]["attention"].erase("first_window")) << run;
    if (run == "njf") olderNjf = j;
    else j["settings"]["init_from"] = olderNjf;
    writeJsonFile(marker, j);
  }
  ExperimentResult older = runExperiment(c, "test", false);
  EXPECT_TRUE(contains(older.skipped, "train trj"));
  EXPECT_TRUE(contains(older.skipped, "train njf"));

  // A run started from a checkpoint its config names is stale when that file changes.
  fs::copy_file(dir / "out" / "njf" / "checkpoints" / "best.pt", dir / "source.pt");
  nlohmann::json ft = test::tinyTrainJson("njf", 3, 16);
  ft["init_from"] = (dir / "source.pt").string();
  writeJsonFile(dir / "ft.json", ft);
  ExperimentConfig fine = c;
  fine.out = (dir / "out-ft").string();
  fine.train_configs = {(dir / "ft.json").string()};
  fine.warm_start.clear();
  EXPECT_FALSE(contains(runExperiment(fine, "test", false).skipped, "train ft"));
  EXPECT_TRUE(contains(runExperiment(fine, "test", false).skipped, "train ft"));
  fs::copy_file(dir / "out" / "trj" / "checkpoints" / "best.pt", dir / "source.pt", fs::copy_options::overwrite_existing);
  // Retraining replaces a finished run: only when asked, else exit 1 naming it.
  try {
    runExperiment(fine, "test", false);
    ADD_FAILURE() << "a stale run was retrained without --overwrite";
  } catch (const OutputExists& e) {
    EXPECT_NE(std::string(e.what()).find("out-ft/ft: holds 'train ft' finished with other settings"), std::string::npos) << e.what();
    EXPECT_EQ(e.code(), ExitCode::usage);
  }
  EXPECT_TRUE(fs::exists(dir / "out-ft" / "ft" / "done.json"));
  EXPECT_FALSE(contains(runExperiment(fine, "test", false, "", /*overwrite=*/true).skipped, "train ft"));

  // NJF's config changes: NJF trains again, and so does TRJ, which starts from it.
  writeJsonFile(dir / "njf.json", test::tinyTrainJson("njf", 4, 16));
  EXPECT_THROW(runExperiment(c, "test", false), OutputExists);
  ExperimentResult third = runExperiment(c, "test", false, "", /*overwrite=*/true);
  EXPECT_TRUE(contains(third.skipped, "dataset"));
  EXPECT_FALSE(contains(third.skipped, "train njf"));
  EXPECT_FALSE(contains(third.skipped, "train trj"));
}

TEST(Experiment, ATrainConfigThatCannotTrainIsNamedByItsFile) {
  // Refused only once its model exists (a parameter both frozen and scaled): the
  // message names the experiment's config file and run, not just "train config".
  setThreadCount(1);
  auto dir = tempDir("experiment-bad-train");
  writeJsonFile(dir / "data.json", tinyDatasetJson({"walk"}));
  writeJsonFile(dir / "njf.json", test::tinyTrainJson("njf", 2, 16));
  nlohmann::json bad = test::tinyTrainJson("trj", 2, 16);
  bad["freeze"] = {"posing"};
  bad["optim"]["lr_scale_prefixes"] = {"posing"};
  bad["optim"]["lr_scale"] = 0.1;
  writeJsonFile(dir / "bad.json", bad);
  ExperimentConfig c;
  c.out = (dir / "out").string();
  c.dataset_config = (dir / "data.json").string();
  c.train_configs = {(dir / "njf.json").string(), (dir / "bad.json").string()};
  c.warm_start = {"bad=njf"};
  c.preview = false;
  const std::string message = inputErrorOf([&] { runExperiment(c, "test", false); });
  EXPECT_NE(message.find((dir / "bad.json").string() + " (train bad)"), std::string::npos) << message;
  EXPECT_NE(message.find("both frozen"), std::string::npos) << message;
}
