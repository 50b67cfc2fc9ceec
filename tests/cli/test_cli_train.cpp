// trj train from the command line: configs with errors give one line naming the key
// or path and exit code 2. A run that trains is in test_cli_train_slow.cpp.
#include <gtest/gtest.h>

#include <fstream>

#include "support/meshes.hpp"
#include "support/files.hpp"
#include "support/run.hpp"

using namespace trj::test;

TEST(CliTrain, ConfigErrorsNameTheKeyAndExit2) {
  auto dir = tempDir("cli-train");
  auto expectBad = [&](const std::string& config, const std::string& needle, const std::string& extra = "") {
    RunResult r = runTrj("train --config " + config + " --out " + (dir / "run").string() + " " + extra, 120);
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.errLines(), 1) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
  };
  expectBad(writeTextFile(dir / "unknown.json", R"({"data": {"dataset": "x"}, "optim": {"lrr": 1}})"),
            "unknown key 'optim.lrr' (did you mean 'optim.lr'?)");
  expectBad(writeTextFile(dir / "type.json", R"({"data": {"dataset": "x"}, "epochs": "many"})"),
            "key 'epochs': expected an integer");
  expectBad(writeTextFile(dir / "missing.json", R"({"data": {"dataset": "/no/such/dataset"}})"),
            "/no/such/dataset: no such dataset folder");
  expectBad(writeTextFile(dir / "range.json", R"({"data": {"dataset": "x"}, "model": {"window": 0}})"),
            "key 'model.window': value 0 is out of range");
  expectBad(writeTextFile(dir / "choice.json", R"({"data": {"dataset": "x"}, "model": {"method": "tjr"}})"),
            "did you mean 'trj'?");
  expectBad(writeTextFile(dir / "freeze.json", R"({"data": {"dataset": "x"}, "freeze": ["posing"]})"),
            "freeze.json: key 'freeze' would keep parameters at their random initialisation");
  expectBad(writeTextFile(dir / "warm.json", R"({"data": {"dataset": "x"}, "init_from": "/no/such.pt"})"), "/no/such.pt");
  expectBad((dir / "nonexistent.json").string(), "nonexistent.json: no such file");
  expectBad(writeTextFile(dir / "syntax.json", "{\"data\": {\"dataset\": \"x\"},, }"), "syntax.json:1:");
  expectBad(writeTextFile(dir / "ok.json", R"({"data": {"dataset": "x"}})"), "unknown key 'optim.nope'", "--set optim.nope=1");
  // A 64-bit value for a 32-bit key is refused by name, not wrapped (5000000000 would
  // become 705032704): a key with a range says the range, one without says the width.
  expectBad((dir / "ok.json").string(), "key 'epochs': value 5e+09 is out of range", "--set epochs=5000000000");
  expectBad((dir / "ok.json").string(), "key 'data.max_sequences': value 5000000000 is out of range (expected a 32-bit integer",
            "--set data.max_sequences=5000000000");
}
