// `trj train --nproc N`: a data-parallel job on this machine without torchrun. This
// process becomes rank 0; ranks 1 .. N-1 are children running the same command line
// (without --nproc), each told its place through torchrun's environment variables.
#pragma once

#include <string>
#include <vector>

#include "trj/dist/data_parallel.hpp"

namespace trj {

struct LocalJob {
  DistEnv env;                    ///< this process's (rank 0)
  std::vector<int> pids;          ///< ranks 1 .. N-1
  std::vector<std::string> logs;  ///< their stdout and stderr, one file each
};

/// Starts ranks 1 .. nproc-1 as children: this program's own command line
/// (/proc/self/cmdline) without --nproc and with `--threads threadsPerRank`, their
/// output in `logFolder`/rank<k>.log (the folder is created). The port is
/// MASTER_PORT when set, else a free loopback port. Throws InputError when WORLD_SIZE
/// is already set (torchrun and --nproc together), RuntimeFailure when a child
/// cannot be started.
LocalJob startLocalRanks(int nproc, int threadsPerRank, const std::string& logFolder);

/// Waits for every child; "" when all exited 0 (or, after an interrupted run, 0 or
/// 130), else one line naming the first rank that failed, its exit code and the last
/// error line of its log.
std::string waitLocalRanks(const LocalJob& job, bool interrupted = false);

/// Ends the children still running (SIGTERM) and reaps them: after rank 0 failed.
/// Returns waitLocalRanks' line for the first child that had already failed (the
/// cause, more often than not), "" when none had.
std::string stopLocalRanks(const LocalJob& job);

}  // namespace trj
