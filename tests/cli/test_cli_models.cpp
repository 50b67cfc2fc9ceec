// The shipped models (models/manifest.json, retarget/shipped_models.hpp): `trj models`
// lists them and checks every file against its size and SHA-256; `trj retarget`
// with no checkpoint picks the model trained on a built-in motion (else the general
// one), --model takes one by name, and a model whose file is not the manifest's is
// refused by name (or, when not asked for by name, left out with a warning).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/meshes.hpp"
#include "support/run.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/sha256.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

const fs::path kModels = fs::path(TRJ_SOURCE_DIR) / "models";

nlohmann::json manifest() { return nlohmann::json::parse(readFile((kModels / "manifest.json").string())); }

/// Runs trj with `dir` as the working directory (where trj looks for models/ first).
RunResult runIn(const fs::path& dir, const std::string& args) {
  const fs::path before = fs::current_path();
  fs::current_path(dir);
  RunResult r = runTrj(args);
  fs::current_path(before);
  return r;
}

}  // namespace

TEST(Sha256, KnownDigests) {
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // 56 bytes: the length no longer fits the first padding block.
  EXPECT_EQ(sha256Hex(std::string(56, 'a')), "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a");
  EXPECT_EQ(sha256Hex(std::string(1000, 'x')).size(), 64u);
}

TEST(CliModels, ListsEveryShippedModelAndItsFileMatchesTheManifest) {
  const nlohmann::json m = manifest();
  EXPECT_EQ(m.at("format"), "trj-models");
  RunResult r = runTrj("models");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (const auto& e : m.at("models")) EXPECT_NE(r.out.find(e.at("name").get<std::string>()), std::string::npos) << r.out;
  r = runTrj("models --json");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto listed = nlohmann::json::parse(r.out);
  ASSERT_EQ(listed.size(), m.at("models").size());
  int64_t bytes = 0;
  for (const auto& e : listed) {
    EXPECT_EQ(e.at("status"), "ok") << e.at("name");
    bytes += e.at("bytes").get<int64_t>();
  }
  EXPECT_LT(bytes, 30'000'000) << "the shipped models are at most about 30 MB";
}

TEST(CliModels, AModelFileThatIsNotTheManifestsIsRefusedByName) {
  auto dir = tempDir("cli-models-broken");
  fs::create_directories(dir / "models" / "general");
  // A manifest whose general model is a copy with one byte changed.
  std::string bytes = readFile((kModels / "general" / "trj.pt").string());
  bytes[bytes.size() / 2] ^= 1;
  writeFileAtomic((dir / "models" / "general" / "trj.pt").string(), bytes);
  nlohmann::json m = manifest();
  nlohmann::json general;
  for (const auto& e : m.at("models"))
    if (e.at("name") == "general") general = e;
  m["models"] = nlohmann::json::array({general});
  writeFileAtomic((dir / "models" / "manifest.json").string(), m.dump(2));
  RunResult r = runIn(dir, "models");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.out.find("checksum differs"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("1 model file missing or not the one the manifest describes"), std::string::npos) << r.err;

  ASSERT_EQ(runTrj("-q make-mesh body --faces 500 --out " + (dir / "body.obj").string()).exitCode, 0);
  r = runIn(dir, "-q retarget --model general --motion walk --frames 4 --mesh body.obj --out out");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("shipped model 'general': checksum differs from the manifest's"), std::string::npos) << r.err;
  r = runIn(dir, "-q retarget --model bogus --motion walk --frames 4 --mesh body.obj --out out");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--model bogus: no shipped model of that name"), std::string::npos) << r.err;
  r = runIn(dir, "-q retarget --model general --checkpoint x.pt --motion walk --mesh body.obj --out out");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("not both"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "body"));
}

TEST(CliModels, RetargetPicksTheModelOfTheMotionElseTheGeneralOne) {
  auto dir = tempDir("cli-models-choice");
  ASSERT_EQ(runTrj("-q make-mesh body --seed 3 --faces 500 --out " + (dir / "body.obj").string()).exitCode, 0);
  std::vector<std::string> perMotion;
  for (const auto& e : manifest().at("models"))
    if (e.at("categories").size() == 1) perMotion.push_back(e.at("name"));
  // Each per-motion model for its motion; the general one for a motion none was trained on alone.
  std::vector<std::pair<std::string, std::string>> cases;
  if (!perMotion.empty()) cases.push_back({perMotion.back(), "models/" + perMotion.back() + "/trj.pt"});
  cases.push_back({"coverage", "models/general/trj.pt"});
  for (const auto& [motion, expected] : cases) {
    const fs::path out = dir / ("out-" + motion);
    RunResult r = runTrj("-q --threads 2 retarget --motion " + motion + " --frames 6 --mesh " + (dir / "body.obj").string() +
                         " --out " + out.string());
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const auto summary = nlohmann::json::parse(readFile((out / "body" / "summary.json").string()));
    EXPECT_NE(summary.at("checkpoint").get<std::string>().find(expected), std::string::npos)
        << motion << ": " << summary.at("checkpoint") << " (" << summary.at("checkpoint_choice") << ")";
  }
  RunResult r = runTrj("-q --threads 2 retarget --model general --motion walk --frames 6 --mesh " + (dir / "body.obj").string() +
                       " --out " + (dir / "named").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto summary = nlohmann::json::parse(readFile((dir / "named" / "body" / "summary.json").string()));
  EXPECT_NE(summary.at("checkpoint").get<std::string>().find("models/general/trj.pt"), std::string::npos);
}

TEST(CliModels, OnlyTheModelTakenIsReadAndABrokenOneFallsBackToTheNext) {
  // A models/ folder with the general model and two per-motion ones, one of them
  // broken: retarget reads and checks only the model it takes.
  const nlohmann::json m = manifest();
  std::vector<nlohmann::json> perMotion;
  nlohmann::json general;
  for (const auto& e : m.at("models")) {
    if (e.at("name") == "general") general = e;
    else if (e.at("categories").size() == 1 && perMotion.size() < 2) perMotion.push_back(e);
  }
  if (perMotion.size() < 2) GTEST_SKIP() << "the manifest lists fewer than two per-motion models";
  auto dir = tempDir("cli-models-lazy");
  nlohmann::json entries = nlohmann::json::array({general});
  for (const auto& e : perMotion) entries.push_back(e);
  for (const auto& e : entries) {
    const fs::path file = dir / "models" / e.at("file").get<std::string>();
    fs::create_directories(file.parent_path());
    fs::copy_file(kModels / e.at("file").get<std::string>(), file);
  }
  nlohmann::json local = m;
  local["models"] = entries;
  writeFileAtomic((dir / "models" / "manifest.json").string(), local.dump(2));
  ASSERT_EQ(runTrj("-q make-mesh body --faces 500 --out " + (dir / "body.obj").string()).exitCode, 0);
  auto breakModel = [&](const nlohmann::json& e) {
    const fs::path file = dir / "models" / e.at("file").get<std::string>();
    std::string bytes = readFile(file.string());
    bytes[bytes.size() / 2] ^= 1;
    fs::remove(file);
    writeFileAtomic(file.string(), bytes);
  };
  auto retarget = [&](const std::string& motion, const std::string& out) {
    RunResult r = runIn(dir, "--threads 2 retarget --motion " + motion + " --frames 4 --mesh body.obj --out " + out);
    EXPECT_EQ(r.exitCode, 0) << r.err;
    const auto summary = nlohmann::json::parse(readFile((dir / out / "body" / "summary.json").string()));
    return std::make_pair(summary.at("checkpoint").get<std::string>(), r.err + r.out);
  };
  const std::string first = perMotion[0].at("name"), second = perMotion[1].at("name");
  breakModel(perMotion[1]);
  // The first motion's model is taken; the broken second one is not read, so not named.
  auto [taken, log] = retarget(first, "a");
  EXPECT_NE(taken.find("models/" + first + "/trj.pt"), std::string::npos) << taken;
  EXPECT_EQ(log.find("left out"), std::string::npos) << log;
  // The second motion's model is broken: left out with a warning naming it, the general one taken.
  std::tie(taken, log) = retarget(second, "b");
  EXPECT_NE(taken.find("models/general/trj.pt"), std::string::npos) << taken;
  EXPECT_NE(log.find("shipped model '" + second + "'"), std::string::npos) << log;
  EXPECT_NE(log.find("left out: checksum differs"), std::string::npos) << log;
}
