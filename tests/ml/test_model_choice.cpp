// Which model animates a motion (retarget.hpp, chooseCheckpoint), exported models
// (train/export_model.hpp), and the evaluation sets of the result tables.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/environment.hpp"
#include "trj/core/error.hpp"
#include "trj/eval/tables.hpp"
#include "trj/retarget/retarget.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/export_model.hpp"

namespace fs = std::filesystem;
using namespace trj;

namespace {

// A small untrained checkpoint whose training config names `categories`.
std::string writeCheckpoint(const fs::path& dir, const std::string& name, const std::vector<std::string>& categories) {
  TrainConfig c;
  c.data.dataset = "data/x";
  c.data.categories = categories;
  c.model.method = Method::njf;
  c.model.posing_hidden = {16};
  c.model.features.face_mlp = {8};
  c.model.features.face_out = 4;
  c.model.features.wks_eigenpairs = 8;
  c.model.features.wks_energies = 4;
  TrjModel model(c.model, 69);
  torch::optim::Adam adam(model->parameters());
  nlohmann::json meta = {{"config", configToJson(c)}, {"pose_dim", 69}, {"step", 7}};
  const std::string path = (dir / name).string();
  saveCheckpoint(path, model, &adam, meta, {{"rng", torch::ones({3})}});
  return path;
}

}  // namespace

TEST(ChooseCheckpoint, TheMotionsOwnCategoryFirstThenAGeneralModel) {
  test::TempDir dir;
  const std::string hop = writeCheckpoint(dir.path, "hop.pt", {"hop"});
  const std::string two = writeCheckpoint(dir.path, "hop_jump.pt", {"hop", "jump"});
  const std::string general = writeCheckpoint(dir.path, "general.pt", {});
  // A built-in category: the most specific model trained on it.
  EXPECT_EQ(chooseCheckpoint({general, two, hop}, "hop").path, hop);
  EXPECT_EQ(chooseCheckpoint({general, two, hop}, "builtin:jump").path, two);
  EXPECT_FALSE(chooseCheckpoint({general, hop}, "hop").warning);
  // A file, or a built-in motion nobody was trained on alone: the general model.
  CheckpointChoice c = chooseCheckpoint({hop, general}, "clips/cmu_131_03.bvh");
  EXPECT_EQ(c.path, general);
  EXPECT_FALSE(c.warning);
  EXPECT_NE(c.reason.find("general"), std::string::npos) << c.reason;
  EXPECT_EQ(chooseCheckpoint({hop, general}, "coverage").path, general);
  // Only per-category models that do not match: the first, with a warning.
  c = chooseCheckpoint({hop, two}, "clips/kneel.bvh");
  EXPECT_EQ(c.path, hop);
  EXPECT_TRUE(c.warning);
  EXPECT_NE(c.reason.find("hop"), std::string::npos) << c.reason;
  EXPECT_THROW(chooseCheckpoint({}, "walk"), InputError);
  EXPECT_THROW(chooseCheckpoint({(dir.path / "absent.pt").string()}, "walk"), InputError);
}

TEST(ExportModel, KeepsTheModelAndMetaDropsTheTrainingState) {
  test::TempDir dir;
  const std::string in = writeCheckpoint(dir.path, "run.pt", {"walk"});
  const std::string out = (dir.path / "slim.pt").string();
  ExportedModel m = exportModel(in, out);
  EXPECT_GT(m.parameters, 0);
  EXPECT_LT(m.bytes, int64_t(fs::file_size(in)));
  LoadedCheckpoint a = loadCheckpoint(in), b = loadCheckpoint(out);
  EXPECT_EQ(b.meta.at("exported_from"), in);
  EXPECT_EQ(b.meta.at("step"), 7);
  EXPECT_TRUE(b.tensors.empty());
  EXPECT_EQ(configToJson(a.config), configToJson(b.config));
  auto pa = a.model->named_parameters(), pb = b.model->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& item : pa) EXPECT_TRUE(torch::equal(item.value(), pb[item.key()])) << item.key();
  // Nothing is overwritten unless asked.
  EXPECT_THROW(exportModel(in, out), OutputExists);
  EXPECT_NO_THROW(exportModel(in, out, true));
}

TEST(EvaluationSets, CategoriesGroupIntoTheSetsAUserReadsTheirOwnRowsFor) {
  EXPECT_EQ(evaluationSet("identity"), "identity");
  EXPECT_EQ(evaluationSet("sweep_knee"), "range sweeps");
  EXPECT_EQ(evaluationSet("mocap_cmu_131_03"), "motion capture");
  EXPECT_EQ(evaluationSet("coverage"), "pose coverage");
  EXPECT_EQ(evaluationSet("walk"), "named motions");

  auto result = [](const std::string& method, const std::string& category, double l2v, long frames) {
    MethodResult r;
    r.method = method;
    r.category = category;
    r.sequences = 1;
    r.frames = frames;
    r.values.frames = frames;
    r.values.l2v_cm = l2v;
    r.values.l2j = 0.1;
    return r;
  };
  // Only named motions: no set table and no set rows (the demo's tables stay as they were).
  std::vector<MethodResult> named = {result("NJF", "walk", 2, 10), result("NJF", "hop", 4, 30)};
  EXPECT_EQ(evaluationSetTableMarkdown(named), "");
  EXPECT_EQ(resultsCsv(named).find("set:"), std::string::npos);
  // With sweeps: the sweeps pool frame-weighted into one column, named motions into another.
  std::vector<MethodResult> all = named;
  all.push_back(result("NJF", "sweep_knee", 1, 10));
  all.push_back(result("NJF", "sweep_hip", 3, 30));
  all.push_back(result("NJF", "identity", 0.5, 5));
  const std::string table = evaluationSetTableMarkdown(all);
  EXPECT_NE(table.find("| method | identity | range sweeps | named motions |"), std::string::npos) << table;
  EXPECT_NE(table.find("| NJF | 0.50 / "), std::string::npos) << table;
  EXPECT_NE(table.find(" 2.50 / "), std::string::npos) << table;  // sweeps (10 * 1 + 30 * 3) / 40
  EXPECT_NE(table.find(" 3.50 / "), std::string::npos) << table;  // named (10 * 2 + 30 * 4) / 40
  const std::string csv = resultsCsv(all);
  EXPECT_NE(csv.find("NJF,set:range sweeps,2,40,2.5,"), std::string::npos) << csv;
  EXPECT_NE(resultsMarkdown(all).find("### by evaluation set"), std::string::npos);
}
