// trj study from the command line: a bad config is one line on stderr naming the
// key, and exit code 2, before anything runs.
#include <gtest/gtest.h>

#include <algorithm>

#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/run.hpp"

using namespace trj::test;

TEST(CliStudy, RefusesBadConfigsNamingTheKey) {
  auto dir = tempDir("cli-study");
  struct Case {
    std::string config, expected;
  };
  for (const Case& c : std::vector<Case>{
           {R"({"factors": []})", "key 'experiment' is required"},
           {R"({"experiment": "e.json", "seeds": [0, -2]})", "seed -2 is negative"},
           {R"({"experiment": "e.json", "factors": [{"name": "f", "levels": [{"name": "a", "stepz": 1}]}]})",
            "unknown key 'factors[0].levels[0].stepz'"},
           {R"({"experiment": "e.json", "plot_factor": "budget"})", "no factor is called 'budget'"},
           {R"({"experiment": ")" + (dir / "missing.json").string() + R"("})", "missing.json"},
       }) {
    const std::string path = writeTextFile(dir / "study.json", c.config);
    RunResult r = runTrj("-q study --config " + path + " --out " + (dir / "out").string());
    EXPECT_EQ(r.exitCode, 2) << c.config << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}
