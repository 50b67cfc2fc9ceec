#include "trj/nn/runtime.hpp"

#include <c10/core/CPUAllocator.h>
#include <sys/mman.h>

#include <Eigen/Core>
#include <cstdlib>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "trj/core/threads.hpp"

namespace trj {

void setThreadCount(int n) {
  if (n < 1) n = 1;
  at::set_num_threads(n);
  Eigen::setNbThreads(n);
  setWorkerThreads(n);
}

int threadCount() { return at::get_num_threads(); }

namespace {

constexpr size_t kLarge = size_t(1) << 20;  // blocks from 1 MiB up are cached
constexpr size_t kAlign = 64;
constexpr size_t kHuge = size_t(2) << 20;  // blocks from 2 MiB up get transparent huge pages

// Every block starts with a header recording its usable size, so the deleter
// (which gets only the pointer) can return it to the right list.
struct Header {
  size_t size;
  char pad[kAlign - sizeof(size_t)];
};
static_assert(sizeof(Header) == kAlign, "header keeps the data aligned");

class CachingCpuAllocator final : public c10::Allocator {
 public:
  explicit CachingCpuAllocator(size_t maxCached) : maxCached_(maxCached) {}

  c10::DataPtr allocate(size_t n) const override {
    void* data = take(n);
    return {data, data, &CachingCpuAllocator::release, c10::Device(c10::DeviceType::CPU)};
  }
  c10::DeleterFnPtr raw_deleter() const override { return &CachingCpuAllocator::release; }

  static CachingCpuAllocator* instance;

 private:
  static size_t rounded(size_t n) { return n < kLarge ? n : (n + kLarge - 1) / kLarge * kLarge; }

  void* take(size_t n) const {
    size_t size = rounded(std::max<size_t>(n, 1));
    if (size >= kLarge) {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = free_.find(size);
      if (it != free_.end() && !it->second.empty()) {
        void* p = it->second.back();
        it->second.pop_back();
        cached_ -= size;
        return p;
      }
    }
    void* raw = nullptr;
    if (size >= kHuge) {
      // Transparent huge pages for large blocks: first touching a 4 KiB page costs
      // 11-15 us on these machines, so a new mesh's first window spent about 0.3 s
      // in page faults; with 2 MiB pages that is 512 times fewer faults. The block
      // is 2 MiB-aligned, its header in its first kAlign bytes and the data after
      // them. Where THP is off, madvise just fails and the block keeps small pages.
      const size_t total = (kAlign + size + kHuge - 1) / kHuge * kHuge;
      if (posix_memalign(&raw, kHuge, total) != 0 || !raw) throw std::bad_alloc();
      madvise(raw, total, MADV_HUGEPAGE);
    } else if (posix_memalign(&raw, kAlign, sizeof(Header) + size) != 0 || !raw) {
      throw std::bad_alloc();
    }
    static_cast<Header*>(raw)->size = size;
    return static_cast<char*>(raw) + sizeof(Header);
  }

  static void release(void* data) {
    if (!data) return;
    Header* h = reinterpret_cast<Header*>(static_cast<char*>(data) - sizeof(Header));
    size_t size = h->size;
    CachingCpuAllocator* self = instance;
    if (size >= kLarge && self) {
      std::lock_guard<std::mutex> lock(self->mutex_);
      if (self->cached_ + size <= self->maxCached_) {
        self->free_[size].push_back(data);
        self->cached_ += size;
        return;
      }
    }
    std::free(h);
  }

  size_t maxCached_;
  mutable std::mutex mutex_;
  mutable std::unordered_map<size_t, std::vector<void*>> free_;
  mutable size_t cached_ = 0;
};

CachingCpuAllocator* CachingCpuAllocator::instance = nullptr;

}  // namespace

void installCachingAllocator(size_t maxCachedBytes) {
  static std::once_flag once;
  std::call_once(once, [&] {
    // Never destroyed: tensors may be freed during static destruction.
    CachingCpuAllocator::instance = new CachingCpuAllocator(maxCachedBytes);
    c10::SetCPUAllocator(CachingCpuAllocator::instance, /*priority=*/100);
  });
}

}  // namespace trj
