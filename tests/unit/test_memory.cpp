// The memory guard (core/memory.hpp): what is available, and files refused before
// they are read when they cannot fit.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/core/memory.hpp"

using namespace trj;

namespace {
struct Limit {  // TRJ_MEMORY_LIMIT_MB for one scope
  explicit Limit(const char* mb) { ::setenv("TRJ_MEMORY_LIMIT_MB", mb, 1); }
  ~Limit() { ::unsetenv("TRJ_MEMORY_LIMIT_MB"); }
};
}  // namespace

TEST(Memory, AvailableIsReadFromTheMachineOrTheEnvironment) {
  ::unsetenv("TRJ_MEMORY_LIMIT_MB");
  EXPECT_GT(availableMemoryBytes(), int64_t(0)) << "a Linux machine reports MemAvailable";
  {
    Limit l("12.5");
    EXPECT_EQ(availableMemoryBytes(), int64_t(12'500'000));
  }
  for (const char* bad : {"", "abc", "-5", "0", "10MB"}) {
    Limit l(bad);
    EXPECT_NE(availableMemoryBytes(), int64_t(0)) << "'" << bad << "' is ignored, not a zero limit";
  }
}

TEST(Memory, BytesAreFormattedInDecimalUnits) {
  EXPECT_EQ(formatBytes(512), "512 bytes");
  EXPECT_EQ(formatBytes(2.5e6), "2.50 MB");
  EXPECT_EQ(formatBytes(41.23e9), "41.2 GB");
  EXPECT_EQ(formatBytes(830e6), "830 MB");
}

TEST(Memory, WorkThatDoesNotFitIsRefusedWithItsSize) {
  Limit l("1");
  EXPECT_NO_THROW(requireMemory(0.9e6, "x", "for it"));
  try {
    requireMemory(3e9, "mesh.obj", "to retarget its 1000000 faces");
    ADD_FAILURE() << "not refused";
  } catch (const RuntimeFailure& e) {
    EXPECT_EQ(std::string(e.what()).rfind("mesh.obj: needs about 3.00 GB to retarget its 1000000 faces, but only 1.00 MB "
                                          "is available", 0), 0u) << e.what();
  }
  // A file larger than what is left is refused before a byte is read.
  auto dir = test::tempDir("memory");
  const std::string big = (dir / "big.bin").string();
  std::ofstream(big, std::ios::binary) << std::string(2'000'000, 'x');
  try {
    readFile(big);
    ADD_FAILURE() << "a 2 MB file was read with 1 MB available";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find(big + ": needs about 2.00 MB to read (the file's size)"), std::string::npos) << e.what();
  }
}
