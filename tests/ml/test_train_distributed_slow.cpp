// Data-parallel `trj train` end to end on loopback: 2 ranks give the parameters one
// process gives with the same global batch and seed; a rank killed or hung makes
// the other stop within the timeout, with the last checkpoint intact and resumable;
// torchrun starts a job (when it is installed).
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <sstream>

#include "support/datasets.hpp"
#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/ranks.hpp"
#include "support/run.hpp"
#include "support/tiny_configs.hpp"
#include "trj/train/checkpoint.hpp"

using namespace trj;
using namespace trj::test;

namespace {

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Four sequences of 24 frames (3 windows of 8 each), TRJ at test sizes, 2 sequences a
// step, bptt over 2 windows (so a step carries state across a window boundary).
std::string writeConfig(const std::filesystem::path& dir, int steps, double timeout) {
  static std::string data;
  if (data.empty()) data = tinyDataset((tempDir("dist-data") / "data").string(), {"walk", "jump", "hop", "dance"}, 24);
  nlohmann::json c = tinyTrainJson("trj", steps, 8);
  c["data"]["dataset"] = data;
  c["batch_sequences"] = 2;
  c["bptt_windows"] = 2;
  c["checkpoint_every"] = 2;
  c["distributed"]["timeout_seconds"] = timeout;
  return writeJsonFile(dir / "train.json", c);
}

std::map<std::string, torch::Tensor> parametersOf(const std::filesystem::path& checkpoint) {
  std::map<std::string, torch::Tensor> p;
  LoadedCheckpoint c = loadCheckpoint(checkpoint.string());
  for (const auto& item : c.model->named_parameters()) p[item.key()] = item.value().detach().clone();
  return p;
}

int64_t stepOf(const std::filesystem::path& checkpoint) { return loadCheckpoint(checkpoint.string()).meta.at("step"); }

// Two ranks of a long run in dir/run, started as torchrun would; returns once rank 0
// has written its first checkpoint.
struct TwoRanks {
  int rank0 = -1, rank1 = -1;
  std::string config;
  std::filesystem::path latest;
};
TwoRanks startTwoRanks(const std::filesystem::path& dir, double timeout) {
  TwoRanks job;
  job.config = writeConfig(dir, 400, timeout);
  const std::string args = "-q --threads 1 train --config " + job.config + " --out " + (dir / "run").string();
  const int port = freePort();
  job.rank0 = startRank(args, 0, 2, port, (dir / "rank0.log").string());
  job.rank1 = startRank(args, 1, 2, port, (dir / "rank1.log").string());
  job.latest = dir / "run" / "checkpoints" / "latest.pt";
  for (int i = 0; i < 1200 && !std::filesystem::exists(job.latest); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(std::filesystem::exists(job.latest)) << slurp(dir / "rank0.log");
  return job;
}

// Sends `sig` to rank 1, then waits up to `wait` s for rank 0: its exit code (none:
// still running) and the seconds it took; rank 1 is killed and reaped after.
std::pair<std::optional<int>, double> signalRank1(const TwoRanks& job, int sig, double wait) {
  signalProcess(job.rank1, sig);
  const auto sent = std::chrono::steady_clock::now();
  const std::optional<int> rc = waitFor(job.rank0, wait);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - sent).count();
  signalProcess(job.rank1, SIGKILL);
  waitProcess(job.rank1);
  return {rc, took};
}

}  // namespace

TEST(TrainDistributed, TwoRanksGiveTheParametersOfOneProcess) {
  auto dir = tempDir("dist-equal");
  const std::string config = writeConfig(dir, 4, 60);
  RunResult one = runTrj("-q --threads 1 train --config " + config + " --out " + (dir / "one").string(), 600);
  ASSERT_EQ(one.exitCode, 0) << one.err;
  RunResult two = runTrj("-q --threads 2 train --nproc 2 --config " + config + " --out " + (dir / "two").string(), 600);
  ASSERT_EQ(two.exitCode, 0) << two.err << slurp(dir / "two" / "ranks" / "rank1.log");
  const auto a = parametersOf(dir / "one" / "checkpoints" / "latest.pt");
  const auto b = parametersOf(dir / "two" / "checkpoints" / "latest.pt");
  ASSERT_EQ(a.size(), b.size());
  // Each rank trains one of the two lanes; the all-reduce adds the two gradients
  // as one process accumulates them (a + b either way), so the parameters agree to
  // floating-point summation order: here exactly. The bound allows for a BLAS or
  // all-reduce that adds in another order (4 steps of Adam at lr 1e-3).
  double worst = 0;
  for (const auto& [name, p] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    worst = std::max(worst, (p - b.at(name)).abs().max().item<double>());
  }
  EXPECT_LE(worst, 1e-6);
  std::cout << "[ measured ] 1 process vs 2 ranks, largest parameter difference " << worst << "\n";
  // Only rank 0 writes the run folder: one metrics log, with every step once.
  EXPECT_EQ(std::count(std::istreambuf_iterator<char>(*std::make_unique<std::ifstream>(dir / "two" / "metrics.jsonl")),
                       std::istreambuf_iterator<char>(), '\n'),
            4);
}

TEST(TrainDistributed, AKilledRankStopsTheOtherAndTheRunResumes) {
  auto dir = tempDir("dist-kill");
  const double timeout = 15;
  const TwoRanks job = startTwoRanks(dir, timeout);
  ASSERT_TRUE(std::filesystem::exists(job.latest));
  const std::string config = job.config;
  const auto latest = job.latest;
  const auto [rc, took] = signalRank1(job, SIGKILL, timeout + 30);
  ASSERT_TRUE(rc.has_value()) << "rank 0 still runs " << timeout + 30 << " s after rank 1 was killed";
  EXPECT_EQ(*rc, 3) << slurp(dir / "rank0.log");
  EXPECT_LE(took, timeout + 5);
  const std::string log = slurp(dir / "rank0.log");
  EXPECT_NE(log.find("trj: error: rank 0 of 2: "), std::string::npos) << log;
  EXPECT_NE(log.find("(rank 1 stopped"), std::string::npos) << log;
  std::cout << "[ measured ] rank 0 stopped " << took << " s after rank 1 was killed\n";

  // The last checkpoint is whole, and one process resumes from it (the global batch
  // is the config's, so the run continues the same).
  const int64_t step = stepOf(latest);
  EXPECT_GE(step, 2);
  RunResult resumed = runTrj("-q --threads 1 train --resume --config " + config + " --set max_steps=" +
                                 std::to_string(step + 2) + " --out " + (dir / "run").string(), 600);
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_EQ(stepOf(latest), step + 2);
}

TEST(TrainDistributed, AHungRankStopsTheOtherWithinTheTimeout) {
  auto dir = tempDir("dist-hang");
  const double timeout = 6;
  const TwoRanks job = startTwoRanks(dir, timeout);
  ASSERT_TRUE(std::filesystem::exists(job.latest));
  const auto latest = job.latest;
  const auto [rc, took] = signalRank1(job, SIGSTOP, timeout + 30);
  ASSERT_TRUE(rc.has_value()) << "rank 0 still runs " << timeout + 30 << " s after rank 1 hung";
  EXPECT_EQ(*rc, 3) << slurp(dir / "rank0.log");
  EXPECT_LE(took, 2 * timeout + 5);  // at most one step's collectives after the hang
  EXPECT_NE(slurp(dir / "rank0.log").find("within 6 s"), std::string::npos) << slurp(dir / "rank0.log");
  std::cout << "[ measured ] rank 0 stopped " << took << " s after rank 1 hung (timeout " << timeout << " s)\n";
  EXPECT_GE(stepOf(latest), 2);
}

TEST(TrainDistributed, TorchrunStartsAJob) {
  if (std::system("command -v torchrun > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "torchrun is not installed (Debian's python3-torch): launch through torchrun not tested";
  auto dir = tempDir("dist-torchrun");
  const std::string config = writeConfig(dir, 2, 60);
  // --redirects 1 --tee 2: Debian 12's torchrun (PyTorch 1.13 on Python 3.11) fails
  // on its own defaults for both (docs/distributed.md).
  const std::string cmd = "timeout 300 torchrun --nnodes 1 --nproc_per_node 2 --rdzv_backend static --master_addr "
                          "127.0.0.1 --master_port " + std::to_string(freePort()) + " --redirects 1 --tee 2 --log_dir " +
                          (dir / "logs").string() + " --no_python " + TRJ_BINARY + " -q --threads 1 train --config " +
                          config + " --out " + (dir / "run").string() + " > " + (dir / "torchrun.log").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_EQ(WEXITSTATUS(status), 0) << slurp(dir / "torchrun.log");
  EXPECT_EQ(stepOf(dir / "run" / "checkpoints" / "latest.pt"), 2);
}
