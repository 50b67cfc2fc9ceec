// Every config the project ships (configs/**/*.json, joint maps aside) parses as
// what it is, and what it refers to is there: an experiment's train configs and warm
// starts, a study's experiment. A train config also builds its model and chooses its
// trainable parameters, so that a freeze or learning-rate prefix that matches
// nothing, or a parameter both frozen and scaled, fails here rather than an hour
// into a study.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "trj/body/pose_features.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/config/eval_config.hpp"
#include "trj/config/json_config.hpp"
#include "trj/config/retarget_config.hpp"
#include "trj/config/train_config.hpp"
#include "trj/data/make_dataset.hpp"
#include "trj/eval/experiment.hpp"
#include "trj/eval/study.hpp"
#include "trj/nn/model.hpp"
#include "trj/train/optimizer.hpp"

using namespace trj;
namespace fs = std::filesystem;

namespace {
const fs::path kSource = TRJ_SOURCE_DIR;

std::vector<fs::path> shippedConfigs() {
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(kSource / "configs"))
    if (e.is_regular_file() && e.path().extension() == ".json" &&
        e.path().parent_path().filename() != "joint_maps")
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// The model of a train config, built as `trj train` builds it on the built-in
// skeleton's poses, and its trainable set.
void checkTrainConfig(const TrainConfig& c, const std::string& origin) {
  const Skeleton& skeleton = smplSkeleton();
  const RowMatrixXd rest = RowMatrixXd::Zero(1, 3 * skeleton.numJoints());
  const int64_t poseDim = poseFeatures(rest, c.model.pose, skeleton.parents).cols();
  TrjModel model(c.model, poseDim);
  TrainableParameters p = trainableParameters(model, c.freeze, c.optim);
  EXPECT_FALSE(p.base.empty() && p.scaled.empty()) << origin;
}
}  // namespace

TEST(ShippedConfigs, EachParsesAsWhatItIsAndItsReferencesExist) {
  const fs::path here = fs::current_path();
  fs::current_path(kSource);  // configs name each other relative to the checkout
  // A train config an experiment warm-starts gets its init_from from the experiment
  // (a frozen part without one is refused on its own): read it as the experiment does.
  std::map<std::string, bool> warmStarted;  // train config path -> warm-started somewhere
  for (const fs::path& file : shippedConfigs()) {
    const nlohmann::json j = readJsonFile(file.string());
    if (!j.contains("train_configs")) continue;
    const std::string origin = fs::relative(file, kSource).string();
    try {
      ExperimentConfig e = parseConfig<ExperimentConfig>(j, origin);
      const auto sources = warmStartSources(e, origin);
      for (const auto& t : e.train_configs) warmStarted[t] |= sources.count(fs::path(t).stem().string()) > 0;
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
  auto trainConfig = [&](const std::string& path) {
    nlohmann::json j = readJsonFile(path);
    if (warmStarted[path] && !j.contains("init_from")) j["init_from"] = "(the experiment's warm start)";
    return parseConfig<TrainConfig>(j, path);
  };
  int counted = 0;
  for (const fs::path& file : shippedConfigs()) {
    const std::string origin = fs::relative(file, kSource).string();
    SCOPED_TRACE(origin);
    const nlohmann::json j = readJsonFile(file.string());
    try {
      if (j.contains("experiment")) {
        StudyConfig s = parseConfig<StudyConfig>(j, origin);
        EXPECT_TRUE(fs::is_regular_file(s.experiment)) << s.experiment;
        parseConfig<ExperimentConfig>(readJsonFile(s.experiment), s.experiment);
      } else if (j.contains("train_configs")) {
        ExperimentConfig e = parseConfig<ExperimentConfig>(j, origin);
        EXPECT_TRUE(fs::is_regular_file(e.dataset_config)) << e.dataset_config;
        for (const auto& t : e.train_configs) EXPECT_TRUE(fs::is_regular_file(t)) << t;
      } else if (j.contains("source")) {
        parseConfig<MakeDatasetConfig>(j, origin);
      } else if (j.contains("checkpoints")) {
        parseConfig<EvalConfig>(j, origin);
      } else if (j.contains("meshes")) {
        parseConfig<RetargetConfig>(j, origin);
      } else {
        TrainConfig t = trainConfig(origin);
        if (!t.init_from.empty() && !warmStarted[origin]) EXPECT_TRUE(fs::is_regular_file(t.init_from)) << t.init_from;
        checkTrainConfig(t, origin);
      }
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
    ++counted;
  }
  fs::current_path(here);
  EXPECT_GT(counted, 40);  // the folder was found and walked
}
