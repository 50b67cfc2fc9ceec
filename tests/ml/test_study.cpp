// trj study's config (every malformed factor, level and plot refused, naming the
// key) and its summary: the mean over motions, then mean and sample sd over seeds.
#include <gtest/gtest.h>

#include <cmath>

#include "support/errors.hpp"
#include "trj/core/error.hpp"
#include "trj/eval/experiment.hpp"
#include "trj/eval/study.hpp"

using namespace trj;

namespace {
nlohmann::json base() {
  nlohmann::json shortLevel = {{"name", "short"}, {"x", 1}, {"train_set", nlohmann::json::array({"max_steps=10"})}};
  nlohmann::json longLevel = {{"name", "long"}, {"x", 4}};
  nlohmann::json budget = {{"name", "budget"}, {"levels", nlohmann::json::array({shortLevel, longLevel})}};
  return {{"experiment", "configs/experiments/x.json"},
          {"factors", nlohmann::json::array({budget})},
          {"plot_factor", "budget"}};
}
std::string refusal(const nlohmann::json& j) {
  return test::inputErrorOf([&] { parseConfig<StudyConfig>(j, "study.json"); });
}
MethodResult row(const std::string& method, const std::string& category, double l2v, std::optional<double> jitter) {
  MethodResult r;
  r.method = method;
  r.category = category;
  r.values.l2v_cm = l2v;
  r.values.jitterRatio = jitter;
  return r;
}
}  // namespace

TEST(StudyConfig, ReadsFactorsLevelsAndDefaults) {
  StudyConfig c = parseConfig<StudyConfig>(base(), "study.json");
  ASSERT_EQ(c.factors.size(), 1u);
  ASSERT_EQ(c.factors[0].levels.size(), 2u);
  EXPECT_EQ(c.factors[0].levels[0].train_set, std::vector<std::string>{"max_steps=10"});
  EXPECT_EQ(c.factors[0].levels[1].x, 4);
  EXPECT_EQ(c.seeds, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(c.splits, (std::vector<std::string>{"train", "val", "test"}));
  // Written back and read again: the same config.
  EXPECT_EQ(configToJson(parseConfig<StudyConfig>(configToJson(c), "again")), configToJson(c));
}

TEST(StudyConfig, RefusesWhatCannotBeRunNamingTheKey) {
  struct Case {
    std::function<void(nlohmann::json&)> change;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{
           {[](nlohmann::json& j) { j.erase("experiment"); }, "key 'experiment' is required"},
           {[](nlohmann::json& j) { j["seeds"] = nlohmann::json::array(); }, "key 'seeds' needs at least one"},
           {[](nlohmann::json& j) { j["seeds"] = {0, -1}; }, "seed -1 is negative"},
           {[](nlohmann::json& j) { j["factors"][0]["levels"][1]["name"] = "short"; }, "two levels are called 'short'"},
           {[](nlohmann::json& j) { j["factors"][0]["levels"][1]["name"] = "a/b"; }, "factors[0].levels[1].name"},
           {[](nlohmann::json& j) { j["factors"][0]["levels"][0]["stepz"] = 1; }, "unknown key 'factors[0].levels[0].stepz'"},
           {[](nlohmann::json& j) { j["factors"][0]["levels"] = nlohmann::json::array(); }, "needs at least one level"},
           {[](nlohmann::json& j) { j["factors"][0]["levels"] = 3; }, "key 'factors[0].levels': expected an array"},
           {[](nlohmann::json& j) { j["factors"].push_back(j["factors"][0]); }, "two factors are called 'budget'"},
           {[](nlohmann::json& j) { j["plot_factor"] = "bodies"; }, "no factor is called 'bodies'"},
           {[](nlohmann::json& j) { j["factors"][0]["levels"][1].erase("x"); }, "level 'long' of 'budget' has no 'x'"},
           {[](nlohmann::json& j) { j["plot_split"] = "val2"; }, "'val2' is not one of 'splits'"},
       }) {
    nlohmann::json j = base();
    c.change(j);
    EXPECT_NE(refusal(j).find(c.expected), std::string::npos) << c.expected << " / got: " << refusal(j);
  }
}

TEST(ExperimentConfig, EvalSplitsAreListedOnceEach) {
  nlohmann::json j = {{"dataset_config", "d.json"}, {"train_configs", {"a.json"}}};
  EXPECT_EQ(parseConfig<ExperimentConfig>(j, "e.json").eval_splits, std::vector<std::string>{"test"});
  j["eval_splits"] = {"test", "val", "test"};
  EXPECT_THROW(parseConfig<ExperimentConfig>(j, "e.json"), InputError);
  j["eval_splits"] = nlohmann::json::array();
  EXPECT_THROW(parseConfig<ExperimentConfig>(j, "e.json"), InputError);
}

TEST(StudySummary, MeansOverMotionsThenMeanAndSampleSdOverSeeds) {
  // Two seeds; motions walk and run; identity and a sweep are not motions; a mocap clip apart.
  auto run = [](double walk, double run, double mocap) {
    std::map<std::string, std::vector<MethodResult>> bySplit;
    bySplit["test"] = {row("TRJ", "walk", walk, 1.0), row("TRJ", "run", run, 0.5), row("TRJ", "identity", 100, {}),
                       row("TRJ", "sweep_knee", 100, 9.0), row("TRJ", "mocap_cmu", mocap, 0.8),
                       row("NJF(M_t)", "walk", 2, 1.0), row("NJF(M_t)", "run", 2, 1.0)};
    bySplit["train"] = {row("TRJ", "walk", 0.5, 1.0), row("TRJ", "run", 0.5, 1.0)};
    return bySplit;
  };
  std::vector<StudyRow> rows = summariseCell({"short"}, {run(1, 3, 4), run(2, 4, 6)}, {"train", "test"});
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].method, "TRJ");
  EXPECT_EQ(rows[1].method, "NJF(M_t)");
  const SeedSpread& t = rows[0].l2v.at("test");  // seeds: (1+3)/2 = 2, (2+4)/2 = 3
  EXPECT_EQ(t.n, 2);
  EXPECT_DOUBLE_EQ(t.mean, 2.5);
  EXPECT_DOUBLE_EQ(t.sd, std::sqrt(0.5));
  EXPECT_DOUBLE_EQ(rows[0].jitter.at("test").mean, 0.75);
  EXPECT_DOUBLE_EQ(rows[0].mocapL2v.mean, 5);
  EXPECT_DOUBLE_EQ(rows[0].mocapJitter.mean, 0.8);
  EXPECT_DOUBLE_EQ(rows[0].l2v.at("train").mean, 0.5);
  EXPECT_EQ(rows[1].l2v.at("train").n, 0);  // NJF has no train rows: no value, not zero
  EXPECT_EQ(rows[1].mocapL2v.n, 0);

  StudyConfig c = parseConfig<StudyConfig>(base(), "study.json");
  c.seeds = {0, 1};
  c.splits = {"train", "test"};
  c.reference = "NJF(M_t)";
  const std::string md = studyMarkdown(c, rows);
  EXPECT_NE(md.find("| short | TRJ | 0.50 ± 0.00 | 2.50 ± 0.71 | 0.75 ± 0.00 | 5.00 ± 1.41 | 0.80 ± 0.00 | 1.25 |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| short | NJF(M_t) | - | 2.00 ± 0.00 |"), std::string::npos) << md;
  const std::string csv = studyCsv(c, rows);
  EXPECT_NE(csv.find("short,\"TRJ\",test,l2v_cm,2.5,0.7071067812,2,2,3\n"), std::string::npos) << csv;
}

TEST(StudySummary, DriftByWindowIsTheMeanOverMotionsThenSeedsOfTheLastSplit) {
  // Two seeds; walk has 3 windows, run 2 (a shorter sequence): window 2 is walk's alone.
  auto drifting = [](const std::string& category, std::vector<double> drift) {
    MethodResult r = row("TRJ", category, 1, 1.0);
    r.values.windowSize = 32;
    r.values.drift_cm = drift;
    r.values.driftFrames.assign(drift.size(), 32);
    return r;
  };
  auto run = [&](double scale) {
    std::map<std::string, std::vector<MethodResult>> bySplit;
    bySplit["test"] = {drifting("walk", {1 * scale, 2 * scale, 3 * scale}), drifting("run", {3 * scale, 4 * scale}),
                       drifting("identity", {100, 100, 100, 100})};  // not a motion: not in the drift
    bySplit["train"] = {drifting("walk", {9, 9, 9, 9, 9})};          // not the last split
    return bySplit;
  };
  std::vector<StudyRow> rows = summariseCell({"short"}, {run(1), run(2)}, {"train", "test"});
  ASSERT_EQ(rows.size(), 1u);
  ASSERT_EQ(rows[0].drift.size(), 3u);
  EXPECT_EQ(rows[0].driftWindow, 32);
  EXPECT_DOUBLE_EQ(rows[0].drift[0].mean, (2 + 4) / 2.0);  // seeds: (1+3)/2 = 2, (2+6)/2 = 4
  EXPECT_DOUBLE_EQ(rows[0].drift[1].mean, (3 + 6) / 2.0);
  EXPECT_DOUBLE_EQ(rows[0].drift[2].mean, (3 + 6) / 2.0);  // walk alone: 3, 6
  EXPECT_DOUBLE_EQ(rows[0].drift[2].sd, std::sqrt(4.5));

  StudyConfig c = parseConfig<StudyConfig>(base(), "study.json");
  c.seeds = {0, 1};
  c.splits = {"train", "test"};
  const std::string md = studyMarkdown(c, rows);
  EXPECT_NE(md.find("by window of 32 frames"), std::string::npos) << md;
  EXPECT_NE(md.find("| short | TRJ | 3.00 | 4.50 | 4.50 |"), std::string::npos) << md;
  EXPECT_NE(studyCsv(c, rows).find("short,\"TRJ\",test,drift_window2_l2v_cm,4.5,2.121320344,2,3,6\n"),
            std::string::npos);
}
