// The experiment config: warm starts and jobs; every malformed entry is refused with the key named.
#include <gtest/gtest.h>

#include "trj/core/error.hpp"
#include "trj/eval/experiment.hpp"

using namespace trj;

namespace {
nlohmann::json base() {
  return {{"dataset_config", "d.json"}, {"train_configs", {"configs/a.json", "configs/b.json", "other/c.json"}}};
}
// The message of the InputError that parsing `j` throws ("" when it parses).
std::string refusal(const nlohmann::json& j) {
  try {
    parseConfig<ExperimentConfig>(j, "exp.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ExperimentConfig, WarmStartsMapRunsToSourcesByConfigStem) {
  nlohmann::json j = base();
  j["warm_start"] = {"a=b", "c=a"};
  ExperimentConfig c = parseConfig<ExperimentConfig>(j, "exp.json");
  auto sources = warmStartSources(c, "exp.json");
  ASSERT_EQ(sources.size(), 2u);
  EXPECT_EQ(sources.at("a"), "b");
  EXPECT_EQ(sources.at("c"), "a");
}

TEST(ExperimentConfig, RefusesMalformedUnknownSelfDoubleAndCyclicWarmStarts) {
  struct Case {
    std::vector<std::string> entries;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{{{"a"}, "not 'run=source'"},
                                         {{"a="}, "not 'run=source'"},
                                         {{"a=zz"}, "'zz' names no train config"},
                                         {{"a=a"}, "from itself"},
                                         {{"a=b", "a=c"}, "two sources"},
                                         {{"a=b", "b=c", "c=a"}, "cycle"}}) {
    nlohmann::json j = base();
    j["warm_start"] = c.entries;
    std::string message = refusal(j);
    EXPECT_NE(message.find("warm_start"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << message;
    EXPECT_NE(message.find("exp.json"), std::string::npos) << message;
  }
}

TEST(ExperimentConfig, RefusesTwoTrainConfigsWithOneRunName) {
  nlohmann::json j = base();
  j["train_configs"] = {"configs/a.json", "other/a.json"};
  EXPECT_NE(refusal(j).find("share the name 'a'"), std::string::npos) << refusal(j);
}

TEST(ExperimentConfig, RowNamesNeedOnePerTrainConfig) {
  nlohmann::json j = base();
  j["names"] = {"TRJ", "NJF"};
  EXPECT_NE(refusal(j).find("key 'names' must have one name per train config"), std::string::npos) << refusal(j);
  j["names"] = {"TRJ", "NJF", "NJF longer"};
  EXPECT_EQ(refusal(j), "");
}

TEST(ExperimentConfig, JobsDefaultToOneAndMustBePositive) {
  EXPECT_EQ(parseConfig<ExperimentConfig>(base(), "exp.json").jobs, 1);
  nlohmann::json j = base();
  j["jobs"] = 2;
  EXPECT_EQ(parseConfig<ExperimentConfig>(j, "exp.json").jobs, 2);
  for (const nlohmann::json bad : {nlohmann::json(0), nlohmann::json(-1), nlohmann::json("two")}) {
    j["jobs"] = bad;
    EXPECT_NE(refusal(j).find("key 'jobs'"), std::string::npos) << bad << ": " << refusal(j);
  }
}
