// The checkpoint harnesses' seeds: checkpoints of the tests' tiny train configs
// (tests/support/tiny_configs.hpp, every width 4: tinyCheckpointConfig) for each
// method, written by saveCheckpoint with an Adam optimizer's state and one extra
// tensor, as training writes them, the NJF(M_t) one once more without the
// optimizer; and their meta records, for fuzz_checkpoint_meta.
// Usage: trj_fuzz_make_checkpoint_corpus <out folder>
//   (writes <out>/checkpoint/seed-* and <out>/checkpoint_meta/seed-*)
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "checkpoint_entry.hpp"
#include "support/tiny_configs.hpp"
#include "trj/core/atomic_file.hpp"

namespace fs = std::filesystem;
using namespace trj;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s <out folder>\n", argv[0]);
    return 1;
  }
  fuzz::initialize();
  const fs::path dir = fs::path(argv[1]) / "checkpoint", metaDir = fs::path(argv[1]) / "checkpoint_meta";
  fs::create_directories(dir);
  fs::create_directories(metaDir);
  int accepted = 0, count = 0;
  try {
    for (const std::string method : {"njf", "trj", "vertex_ode"}) {
      const nlohmann::json j = fuzz::tinyCheckpointConfig(method);
      const TrainConfig cfg = parseConfig<TrainConfig>(j, "tiny " + method);
      const int64_t poseDim = 9;  // 3 joints, 3 numbers each
      TrjModel model(cfg.model, poseDim);
      torch::optim::Adam adam(model->parameters());
      const nlohmann::json meta = fuzz::tinyCheckpointMeta(cfg);
      const std::string path = (dir / ("seed-" + method)).string();
      saveCheckpoint(path, model, &adam, meta, {{"state", torch::ones({2, 3})}});
      accepted += fuzz::checkpoint(readFile(path));
      ++count;
      std::ofstream(metaDir / ("seed-" + method)) << meta.dump(1);
      accepted += fuzz::checkpointMeta(meta.dump(1));
      ++count;
      if (method != std::string("njf")) continue;
      saveCheckpoint(path + "-no-optimizer", model, nullptr, meta, {});
      accepted += fuzz::checkpoint(readFile(path + "-no-optimizer"));
      ++count;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_checkpoint_corpus: %s\n", e.what());
    return 3;
  }
  std::printf("%-15s %3d seeds, %3d accepted by the reader\n", "checkpoint(_meta)", count, accepted);
  return 0;
}
