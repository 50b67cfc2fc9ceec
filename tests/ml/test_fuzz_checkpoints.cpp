// The checkpoints that once broke the checkpoint fuzzing harness
// (tests/data/fuzz/checkpoint/, docs/fuzzing.md), replayed in the normal build: each
// must be refused with a trj::Error naming the file, or load, never let another
// exception escape (a LibTorch error type loadCheckpoint did not expect).
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "trj/core/error.hpp"
#include "trj/train/checkpoint.hpp"

namespace fs = std::filesystem;
using namespace trj;

TEST(FuzzCheckpoints, KeptInputsAreRefusedByNameOrLoad) {
  const fs::path dir = fs::path(TRJ_SOURCE_DIR) / "tests" / "data" / "fuzz" / "checkpoint";
  int replayed = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string path = e.path().string();
    std::unique_ptr<torch::optim::Optimizer> optimizer;
    try {
      loadCheckpoint(path, [&](TrjModel& model) {
        optimizer = std::make_unique<torch::optim::Adam>(model->parameters());
        return optimizer.get();
      });
    } catch (const Error& err) {
      EXPECT_EQ(std::string(err.what()).rfind(path + ": ", 0), 0u) << err.what();
    } catch (const std::exception& err) {
      ADD_FAILURE() << path << ": " << err.what();
    }
    ++replayed;
  }
  EXPECT_GE(replayed, 2);
  std::printf("checkpoint: %d kept inputs replayed\n", replayed);
}
