#include "trj/dist/local_launch.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "trj/core/error.hpp"
#include "trj/core/subprocess.hpp"

namespace trj {

namespace {

// A port the kernel reports free on 127.0.0.1 (bound to port 0, then released: another
// program could take it before rank 0 listens, and the job would then fail on "port
// in use" with exit code 2).
int freeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw RuntimeFailure("--nproc: cannot open a socket to find a free port");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0;
  ::close(fd);
  if (!ok) throw RuntimeFailure("--nproc: cannot find a free port on 127.0.0.1 (set MASTER_PORT)");
  return ntohs(a.sin_port);
}

// This process's arguments after argv[0], from /proc/self/cmdline.
std::vector<std::string> ownArguments() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (size_t i = 0; i < all.size();) {
    const size_t end = all.find('\0', i);
    args.push_back(all.substr(i, end == std::string::npos ? std::string::npos : end - i));
    if (end == std::string::npos) break;
    i = end + 1;
  }
  if (args.empty()) throw RuntimeFailure("--nproc: cannot read this process's command line");
  args.erase(args.begin());
  return args;
}

// `args` without `--name value` / `--name=value`.
std::vector<std::string> without(const std::vector<std::string>& args, const std::string& name) {
  std::vector<std::string> kept;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == name) {
      ++i;  // and its value
      continue;
    }
    if (args[i].rfind(name + "=", 0) == 0) continue;
    kept.push_back(args[i]);
  }
  return kept;
}

void setEnv(const char* name, const std::string& value) { ::setenv(name, value.c_str(), 1); }

}  // namespace

LocalJob startLocalRanks(int nproc, int threadsPerRank, const std::string& logFolder) {
  if (const char* w = std::getenv("WORLD_SIZE"); w && *w && std::string(w) != "1")
    throw InputError("--nproc", "WORLD_SIZE is already set (" + std::string(w) +
                                    "): start the job with torchrun or with --nproc, not both");
  LocalJob job;
  job.env.worldSize = nproc;
  job.env.masterAddr = "127.0.0.1";
  const char* port = std::getenv("MASTER_PORT");
  // WORLD_SIZE is unset or 1 here, so reading the environment only checks MASTER_PORT.
  job.env.masterPort = port && *port ? distEnvFromEnvironment().masterPort : freeLoopbackPort();
  std::vector<std::string> argv{currentExecutable(), "--threads", std::to_string(threadsPerRank)};
  for (const std::string& a : without(without(ownArguments(), "--nproc"), "--threads")) argv.push_back(a);
  std::error_code ec;
  std::filesystem::create_directories(logFolder, ec);
  if (ec) throw RuntimeFailure(logFolder + ": cannot create the ranks' log folder: " + ec.message());
  setEnv("WORLD_SIZE", std::to_string(nproc));
  setEnv("MASTER_ADDR", job.env.masterAddr);
  setEnv("MASTER_PORT", std::to_string(job.env.masterPort));
  for (int r = 1; r < nproc; ++r) {
    setEnv("RANK", std::to_string(r));
    setEnv("LOCAL_RANK", std::to_string(r));
    const std::string log = (std::filesystem::path(logFolder) / ("rank" + std::to_string(r) + ".log")).string();
    std::ofstream(log, std::ios::trunc).close();  // this job's output only
    try {
      job.pids.push_back(startProcess(argv, log));
    } catch (...) {
      stopLocalRanks(job);
      throw;
    }
    job.logs.push_back(log);
  }
  setEnv("RANK", "0");
  setEnv("LOCAL_RANK", "0");
  return job;
}

namespace {

std::string describeFailure(const LocalJob& job, size_t i, int rc) {
  const std::string last = lastLineStartingWith(job.logs[i], "trj: error: ");
  return "rank " + std::to_string(i + 1) + " exited with code " + std::to_string(rc) +
         (last.empty() ? "" : ": " + last.substr(12)) + " (log: " + job.logs[i] + ")";
}

}  // namespace

std::string waitLocalRanks(const LocalJob& job, bool interrupted) {
  std::string failure;
  for (size_t i = 0; i < job.pids.size(); ++i) {
    const int rc = waitProcess(job.pids[i]);
    if (rc != 0 && !(interrupted && rc == 130) && failure.empty()) failure = describeFailure(job, i, rc);
  }
  return failure;
}

std::string stopLocalRanks(const LocalJob& job) {
  std::string failure;
  std::vector<bool> running(job.pids.size(), false);
  for (size_t i = 0; i < job.pids.size(); ++i) {
    const std::optional<int> rc = pollProcess(job.pids[i]);
    if (!rc) running[i] = true;
    else if (*rc != 0 && failure.empty()) failure = describeFailure(job, i, *rc);
  }
  for (size_t i = 0; i < job.pids.size(); ++i)
    if (running[i]) signalProcess(job.pids[i], SIGTERM);
  for (size_t i = 0; i < job.pids.size(); ++i)
    if (running[i]) waitProcess(job.pids[i]);
  return failure;
}

}  // namespace trj
