// Data-parallel jobs from tests: ranks of `trj train` started the way torchrun
// starts them (RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT in the environment), on
// loopback.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "trj/core/subprocess.hpp"

namespace trj::test {

/// A loopback port free at the time of asking.
inline int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

/// Starts `TRJ_BINARY args` (shell-free: args split on spaces) as rank `rank` of
/// `world`, output to `log`; returns its pid.
inline int startRank(const std::string& args, int rank, int world, int port, const std::string& log) {
  std::vector<std::string> argv{TRJ_BINARY};
  std::istringstream words(args);
  for (std::string w; words >> w;) argv.push_back(w);
  ::setenv("WORLD_SIZE", std::to_string(world).c_str(), 1);
  ::setenv("RANK", std::to_string(rank).c_str(), 1);
  ::setenv("LOCAL_RANK", std::to_string(rank).c_str(), 1);
  ::setenv("MASTER_ADDR", "127.0.0.1", 1);
  ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
  const int pid = startProcess(argv, log);
  for (const char* v : {"WORLD_SIZE", "RANK", "LOCAL_RANK", "MASTER_ADDR", "MASTER_PORT"}) ::unsetenv(v);
  return pid;
}

/// The exit code of `pid`, waiting at most `seconds` (std::nullopt: still running).
inline std::optional<int> waitFor(int pid, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (auto rc = pollProcess(pid)) return rc;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return std::nullopt;
}

}  // namespace trj::test
