// Child processes: start a program with its output going to a log file, poll it,
// signal it. Used to run an experiment's trainings side by side, each in its own
// trj process (its own LibTorch thread pool and random generator, so every run is
// exactly what the same `trj train` gives on its own at that thread count).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace trj {

/// The running program's own executable (/proc/self/exe, resolved). Throws
/// RuntimeFailure when it cannot be read.
std::string currentExecutable();

/// Starts `argv[0]` (a path, not searched in PATH) with arguments `argv`, stdin
/// from /dev/null, stdout and stderr appended to `logFile` (created if missing).
/// Returns the child's pid. Throws RuntimeFailure naming the program or the log.
int startProcess(const std::vector<std::string>& argv, const std::string& logFile);

/// The exit code of child `pid` once it has ended (128 + the signal's number when
/// a signal ended it), reaping it; std::nullopt while it runs. Never blocks.
std::optional<int> pollProcess(int pid);

/// Blocks until child `pid` ends; its exit code as pollProcess gives it.
int waitProcess(int pid);

/// Sends signal `sig` to child `pid` (no error if it has already ended).
void signalProcess(int pid, int sig);

/// The last line of `path` that starts with `prefix` ("" when none, or the file
/// cannot be read): a child's error line from its log.
std::string lastLineStartingWith(const std::string& path, const std::string& prefix);

}  // namespace trj
