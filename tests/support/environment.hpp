// Test helpers for the process environment.
#pragma once

#include <cstdlib>
#include <string>

namespace trj::test {

/// Sets PATH for its lifetime (e.g. to a folder without ffmpeg), then restores it.
struct PathGuard {
  std::string saved;
  explicit PathGuard(const std::string& path) : saved(std::getenv("PATH") ? std::getenv("PATH") : "") {
    ::setenv("PATH", path.c_str(), 1);
  }
  ~PathGuard() { ::setenv("PATH", saved.c_str(), 1); }
};

}  // namespace trj::test
