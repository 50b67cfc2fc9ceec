#include "trj/core/memory.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>

#include "trj/core/error.hpp"

namespace trj {

namespace {

// The first number in `path`, or -1 ("max", missing, unreadable).
int64_t readNumber(const char* path) {
  std::ifstream in(path);
  long long v = -1;
  if (!(in >> v)) return -1;
  return v;
}

int64_t memAvailable() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  long long kb = 0;
  std::string unit;
  while (in >> key >> kb) {
    std::getline(in, unit);
    if (key == "MemAvailable:") return int64_t(kb) * 1024;
  }
  return -1;
}

// What the memory cgroup leaves, or -1 when there is no limit.
int64_t cgroupLeft() {
  int64_t limit = readNumber("/sys/fs/cgroup/memory.max"), used = readNumber("/sys/fs/cgroup/memory.current");
  if (limit < 0) {
    limit = readNumber("/sys/fs/cgroup/memory/memory.limit_in_bytes");
    used = readNumber("/sys/fs/cgroup/memory/memory.usage_in_bytes");
  }
  // v1 reports "no limit" as a page-rounded INT64_MAX.
  if (limit < 0 || limit > (int64_t(1) << 60)) return -1;
  return std::max<int64_t>(0, limit - std::max<int64_t>(0, used));
}

}  // namespace

int64_t availableMemoryBytes() {
  if (const char* env = std::getenv("TRJ_MEMORY_LIMIT_MB")) {
    char* end = nullptr;
    const double mb = std::strtod(env, &end);
    if (end != env && *end == '\0' && mb > 0 && mb < 1e12) return int64_t(mb * 1e6);
  }
  const int64_t a = memAvailable(), c = cgroupLeft();
  if (a < 0) return std::max<int64_t>(0, c);
  return c < 0 ? a : std::min(a, c);
}

std::string formatBytes(double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB"};
  int u = 0;
  while (bytes >= 1000 && u < 5) bytes /= 1000, ++u;
  char buf[32];
  if (u == 0) std::snprintf(buf, sizeof buf, "%.0f bytes", bytes);
  else std::snprintf(buf, sizeof buf, bytes < 10 ? "%.2f %s" : bytes < 100 ? "%.1f %s" : "%.0f %s", bytes, units[u]);
  return buf;
}

void requireMemory(double bytes, const std::string& where, const std::string& what) {
  const int64_t available = availableMemoryBytes();
  if (available <= 0 || !(bytes > double(available))) return;
  throw RuntimeFailure(where + ": needs about " + formatBytes(bytes) + " " + what + ", but only " +
                       formatBytes(double(available)) + " is available (refused before starting; " +
                       "TRJ_MEMORY_LIMIT_MB sets the limit trj assumes)");
}

}  // namespace trj
