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

// The input that ran the checkpoint harness out of memory: a consistent archive whose
// data.pkl gives a 1.7 GB string length. LibTorch allocated the 1.7 GB before finding
// the bytes missing; trj refuses the file before LibTorch reads it.
TEST(FuzzCheckpoints, APickleLengthBeyondTheFileIsRefusedBeforeLibTorchReadsIt) {
  const std::string path =
      (fs::path(TRJ_SOURCE_DIR) / "tests" / "data" / "fuzz" / "checkpoint" / "huge-pickle-string.pt").string();
  try {
    loadCheckpoint(path);
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": archive/data.pkl: not a valid pickle: BINUNICODE of 1701339906 bytes"),
              std::string::npos)
        << e.what();
  }
}
