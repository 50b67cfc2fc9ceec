// The inputs that once broke a fuzzing harness, kept under tests/data/fuzz/<reader>/
// (docs/fuzzing.md), replayed through the harness's own entry point
// (fuzz/entry_points.hpp) in the normal build: each must now be refused with a
// trj::Error or read in keeping with the reader's contract, never crash or throw
// anything else. The checkpoint harness needs LibTorch; its inputs are replayed by
// tests/ml/test_fuzz_checkpoints.cpp (and by scripts/fuzz.sh, as one of its corpora),
// not here, and the experiment and study configs by scripts/fuzz.sh (their parsers
// live in trj_ml).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "../../fuzz/entry_points.hpp"
#include "trj/core/atomic_file.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path& keptInputs() {
  static const fs::path root = fs::path(TRJ_SOURCE_DIR) / "tests" / "data" / "fuzz";
  return root;
}

/// The folders the normal build cannot replay, and why.
bool replayedElsewhere(const std::string& reader) { return reader == "checkpoint"; }

std::vector<fs::path> inputsOf(const std::string& reader) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(keptInputs() / reader, ec))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

class Replay : public ::testing::TestWithParam<trj::fuzz::EntryPoint> {};

TEST_P(Replay, KeptInputsAreRefusedOrReadCorrectly) {
  trj::fuzz::initialize();
  const trj::fuzz::EntryPoint& entry = GetParam();
  int replayed = 0, skipped = 0;
  for (const fs::path& file : inputsOf(entry.name)) {
    const std::string input = trj::readFile(file.string());
    if (std::string(entry.name) == "config" && !trj::fuzz::hasConfigKind(input.substr(0, input.find('\n')))) {
      ++skipped;  // an experiment or study config: only the harness links their parsers
      continue;
    }
    try {
      entry.run(input);
    } catch (const std::exception& e) {
      ADD_FAILURE() << file.string() << ": " << e.what();
    }
    ++replayed;
  }
  std::printf("%s: %d kept inputs replayed, %d left to the fuzzing harness\n", entry.name, replayed, skipped);
}

INSTANTIATE_TEST_SUITE_P(fuzz_regress, Replay, ::testing::ValuesIn(trj::fuzz::entryPoints()),
                         [](const ::testing::TestParamInfo<trj::fuzz::EntryPoint>& info) {
                           return std::string(info.param.name);
                         });

// Every folder of kept inputs belongs to a harness, so that none is silently skipped.
TEST(fuzz_regress, EveryFolderHasAnEntryPoint) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(keptInputs(), ec)) {
    if (!e.is_directory()) continue;
    const std::string name = e.path().filename().string();
    const auto& all = trj::fuzz::entryPoints();
    const bool known = std::any_of(all.begin(), all.end(), [&](const auto& p) { return name == p.name; });
    EXPECT_TRUE(known || replayedElsewhere(name)) << e.path() << " matches no fuzzing entry point";
  }
}

}  // namespace
