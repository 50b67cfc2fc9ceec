// Process-wide settings of the numerical runtime, behind a header that does not
// pull in LibTorch.
#pragma once

#include <cstddef>

namespace trj {

/// Threads for LibTorch's intra-op pool, OpenMP (OpenBLAS) and trj's own loops. n >= 1.
void setThreadCount(int n);
/// The current LibTorch intra-op thread count.
int threadCount();

/// Installs a caching CPU allocator for LibTorch tensors (idempotent). On these
/// machines the first touch of a fresh page costs 11-15 us (docs/method.md section 8),
/// and glibc returns every large block to the kernel on free, so a training step
/// that allocates and frees a few GB of activations spends most of its time in
/// page faults. The cache keeps freed blocks of 1 MiB and more (sizes rounded up
/// to 1 MiB) and hands them out again; it holds at most `maxCachedBytes` idle.
void installCachingAllocator(size_t maxCachedBytes = size_t(8) << 30);

}  // namespace trj
