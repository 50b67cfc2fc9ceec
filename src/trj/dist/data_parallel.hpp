// Data-parallel training across processes and machines on LibTorch's own
// distributed layer (c10d): ranks meet through a TCPStore, talk through Gloo
// (TCP; loopback on one machine), and average their gradients with one
// all-reduce per bucket of parameters. The environment is torchrun's, so
// `torchrun --nnodes N --nproc-per-node K ...` or any scheduler that sets the
// same variables starts a job.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace trj {

/// torchrun's contract: RANK, LOCAL_RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT.
struct DistEnv {
  int rank = 0;                          ///< 0 .. worldSize - 1
  int localRank = 0;                     ///< the rank's index on its machine
  int worldSize = 1;                     ///< 1: no distributed job
  std::string masterAddr = "127.0.0.1";  ///< where rank 0 listens (TCPStore)
  int masterPort = 29500;
  /// torchrun's agent already serves a TCPStore at MASTER_ADDR:MASTER_PORT
  /// (TORCHELASTIC_USE_AGENT_STORE=True): every rank joins it as a client, under
  /// the agent's prefix for this attempt (TORCHELASTIC_RESTART_COUNT).
  bool agentStore = false;
  int restartCount = 0;
  bool distributed() const { return worldSize > 1; }
};

/// Reads the environment through `get` (default: getenv). Unset WORLD_SIZE (or 1):
/// a single process. Throws InputError naming the variable for a value that is not
/// a number, a rank outside 0 .. WORLD_SIZE - 1, a port outside 1 .. 65535, or a
/// distributed job without RANK.
DistEnv distEnvFromEnvironment(const std::function<const char*(const char*)>& get = nullptr);

/// What one gradient average sent: the bytes each rank contributed (float32
/// gradients), the all-reduce calls (buckets) and the seconds they took.
struct AllReduceStats {
  int64_t bytes = 0;
  int calls = 0;
  double seconds = 0;
};

/// One rank's membership of a job. Every collective call must be made by every
/// rank in the same order; a rank that dies or stops answering makes the others'
/// calls fail after `timeout` with RuntimeFailure naming this rank and the call.
class DataParallel {
 public:
  /// Meets the other ranks (rank 0 hosts the TCPStore at MASTER_ADDR:MASTER_PORT).
  /// Throws InputError for a port rank 0 cannot listen on (in use), RuntimeFailure
  /// when the others do not all arrive within `timeout`.
  DataParallel(const DistEnv& env, std::chrono::milliseconds timeout);
  ~DataParallel();
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;

  int rank() const { return env_.rank; }
  int worldSize() const { return env_.worldSize; }

  /// Every rank's `hash` of `what` (e.g. the resolved training config) must equal
  /// rank 0's; throws InputError "rank k's <what> differs from rank 0's" on every rank.
  void checkSame(const std::string& what, uint64_t hash);
  /// Copies rank `root`'s values into every rank's tensors (in place, no graph;
  /// the same shapes on every rank).
  void broadcast(const std::vector<torch::Tensor>& tensors, int root = 0);
  /// Replaces each parameter's gradient by its mean over the ranks: gradients are
  /// packed into buckets of at most `bucketBytes` (one all-reduce each, not one per
  /// parameter), each with one flag per parameter: a gradient some rank lacks counts
  /// as zeros there, one no rank has stays undefined.
  AllReduceStats averageGradients(const std::vector<torch::Tensor>& parameters,
                                  int64_t bucketBytes = int64_t(25) << 20);
  /// The same with the sum over the ranks instead of the mean (for losses that are
  /// already divided by the global batch).
  AllReduceStats sumGradients(const std::vector<torch::Tensor>& parameters, int64_t bucketBytes = int64_t(25) << 20);
  /// The sum of `x` over the ranks (losses for the log).
  double sum(double x);
  /// Element-wise sums over the ranks, in one call (every rank passes as many).
  std::vector<double> sum(const std::vector<double>& x);
  /// Returns once every rank has called it.
  void barrier();

 private:
  struct Impl;
  AllReduceStats reduceGradients(const std::vector<torch::Tensor>& parameters, int64_t bucketBytes, bool mean);
  DistEnv env_;
  std::chrono::milliseconds timeout_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trj
