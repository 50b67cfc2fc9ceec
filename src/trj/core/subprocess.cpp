#include "trj/core/subprocess.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "trj/core/error.hpp"

extern char** environ;

namespace trj {

std::string currentExecutable() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw RuntimeFailure("cannot find this program's executable (/proc/self/exe): " + ec.message());
  return p.string();
}

int startProcess(const std::vector<std::string>& argv, const std::string& logFile) {
  TRJ_ASSERT(!argv.empty(), "startProcess needs a program");
  // Open the log here, not in the child, so that a bad path is an error naming it.
  const int log = ::open(logFile.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (log < 0) throw RuntimeFailure(logFile + ": cannot open for writing: " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, log, 1);
  posix_spawn_file_actions_adddup2(&actions, log, 2);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(log);
  if (rc != 0) throw RuntimeFailure(argv[0] + ": cannot start: " + std::strerror(rc));
  return int(pid);
}

namespace {
int exitCodeOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 128;
}
}  // namespace

std::optional<int> pollProcess(int pid) {
  int status = 0;
  pid_t r;
  do r = ::waitpid(pid, &status, WNOHANG);
  while (r < 0 && errno == EINTR);
  if (r == 0) return std::nullopt;
  if (r < 0) throw RuntimeFailure("waiting for process " + std::to_string(pid) + ": " + std::strerror(errno));
  return exitCodeOf(status);
}

int waitProcess(int pid) {
  int status = 0;
  pid_t r;
  do r = ::waitpid(pid, &status, 0);
  while (r < 0 && errno == EINTR);
  if (r < 0) throw RuntimeFailure("waiting for process " + std::to_string(pid) + ": " + std::strerror(errno));
  return exitCodeOf(status);
}

void signalProcess(int pid, int sig) { ::kill(pid, sig); }

std::string lastLineStartingWith(const std::string& path, const std::string& prefix) {
  std::ifstream in(path);
  std::string last;
  for (std::string line; std::getline(in, line);)
    if (line.compare(0, prefix.size(), prefix) == 0) last = line;
  return last;
}

}  // namespace trj
