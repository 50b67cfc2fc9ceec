// The caching CPU allocator (nn/runtime.hpp): aligned blocks of every size class,
// large blocks handed out again after they are freed, and tensors that work.
#include <gtest/gtest.h>

#include <cstdint>

#include "trj/nn/runtime.hpp"

using namespace trj;

TEST(CachingAllocator, AlignedBlocksReusedAndUsable) {
  installCachingAllocator();
  for (int64_t n : {int64_t(1), int64_t(1000), int64_t(300000), int64_t(1) << 20, (int64_t(3) << 20) + 5}) {
    SCOPED_TRACE(n);
    void* first = nullptr;
    for (int round = 0; round < 2; ++round) {
      torch::Tensor t = torch::empty({n}, torch::kFloat);
      EXPECT_EQ(reinterpret_cast<uintptr_t>(t.data_ptr()) % 64, 0u);
      t.fill_(float(round + 1));
      EXPECT_EQ(t.sum().item<double>(), double(n) * (round + 1));
      if (round == 0) first = t.data_ptr();
      // Blocks of 1 MiB and more come back from the cache (4 bytes a float).
      else if (n * 4 >= (int64_t(1) << 20)) EXPECT_EQ(t.data_ptr(), first);
    }
  }
}
