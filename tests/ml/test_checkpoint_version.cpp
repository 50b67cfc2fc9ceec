// Checkpoints carry their format version (train/checkpoint.hpp kCheckpointVersion):
// every checkpoint written is stamped, and one of another version, or without the
// trj format mark, is refused with a message naming the file and both versions.
#include <gtest/gtest.h>

#include <filesystem>

#include "support/meshes.hpp"
#include "support/tiny_configs.hpp"
#include "trj/core/error.hpp"
#include "trj/train/checkpoint.hpp"

using namespace trj;
namespace fs = std::filesystem;

namespace {

std::string refusal(const std::string& path) {
  try {
    loadCheckpoint(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(CheckpointVersion, WrittenCheckpointsAreStampedAndOtherVersionsRefused) {
  const fs::path dir = test::tempDir("checkpoint-version");
  const TrainConfig cfg = parseConfig<TrainConfig>(test::tinyTrainJson("njf", 3, 4), "tiny njf");
  TrjModel model(cfg.model, 9);
  const nlohmann::json base = {{"config", configToJson(cfg)}, {"pose_dim", 9}};
  auto write = [&](const std::string& name, const nlohmann::json& meta) {
    const std::string path = (dir / name).string();
    saveCheckpoint(path, model, nullptr, meta, {});
    return path;
  };
  const LoadedCheckpoint c = loadCheckpoint(write("stamped.pt", base));
  EXPECT_EQ(c.meta.at("format"), "trj-checkpoint");
  EXPECT_EQ(c.meta.at("version"), kCheckpointVersion);

  nlohmann::json newer = base;
  newer["version"] = kCheckpointVersion + 1;
  const std::string n = write("newer.pt", newer);
  EXPECT_EQ(refusal(n), n + ": checkpoint format version 2 is newer than this trj reads (1): update trj");
  nlohmann::json older = base;
  older["version"] = 0;
  const std::string o = write("older.pt", older);
  EXPECT_NE(refusal(o).find(o + ": checkpoint format version 0 is older than this trj reads (1)"), std::string::npos);
  nlohmann::json foreign = base;
  foreign["format"] = "something-else";
  const std::string f = write("foreign.pt", foreign);
  EXPECT_EQ(refusal(f), f + ": not a trj checkpoint (its meta record has no format 'trj-checkpoint')");
  nlohmann::json text = base;
  text["version"] = "1";
  const std::string t = write("text.pt", text);
  EXPECT_NE(refusal(t).find("no integer format 'version'"), std::string::npos);
}
