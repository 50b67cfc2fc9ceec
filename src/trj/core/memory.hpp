// Memory this machine can still give, and refusing work up front that would not
// fit: a mesh or motion too large is an error naming it and its estimated size,
// not an out-of-memory kill halfway through.
#pragma once

#include <cstdint>
#include <string>

namespace trj {

/// Bytes this process may still allocate: the smaller of the kernel's MemAvailable
/// (/proc/meminfo) and what the memory cgroup leaves (v2 memory.max - memory.current,
/// or v1 limit_in_bytes - usage_in_bytes). The environment variable
/// TRJ_MEMORY_LIMIT_MB, when set to a positive number, replaces it (to leave room for
/// other work, or in tests). 0 when nothing can be read (then nothing is refused).
int64_t availableMemoryBytes();

/// "830 MB", "41.2 GB": bytes in decimal units, three significant digits.
std::string formatBytes(double bytes);

/// Throws RuntimeFailure (exit 3) "<where>: needs about <bytes> <what>, but only
/// <available> is available (...)" when `bytes` exceeds availableMemoryBytes().
void requireMemory(double bytes, const std::string& where, const std::string& what);

}  // namespace trj
