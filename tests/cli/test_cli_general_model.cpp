// The general model shipped in models/general/ (scripts/train-general.sh): trj
// retarget uses it when no checkpoint is given, and it keeps the rest pose: the
// identity motion on a body it never saw comes out as the input mesh.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/meshes.hpp"
#include "support/run.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {
const fs::path kModels = fs::path(TRJ_SOURCE_DIR) / "models" / "general";

// Mean distance between corresponding vertices after removing each mesh's centroid (L2-V).
double centredError(const Vertices& a, const Vertices& b) {
  const Eigen::RowVector3d ca = a.colwise().mean(), cb = b.colwise().mean();
  return ((a.rowwise() - ca) - (b.rowwise() - cb)).rowwise().norm().mean();
}
}  // namespace

TEST(GeneralModel, IsShippedWithItsMetrics) {
  for (const char* f : {"trj.pt", "njf.pt", "njf-paper.pt", "metrics.md", "README.md"})
    EXPECT_TRUE(fs::exists(kModels / f)) << (kModels / f) << " is part of the repository";
}

TEST(GeneralModel, RetargetWithoutACheckpointUsesItAndKeepsTheRestPose) {
  auto dir = tempDir("cli-general-model");
  // A built-in body whose shape the general model never trained on, at its training
  // resolution (508 faces; at 2,032 faces the rest pose moves by 0.26 cm, 0.88 with the
  // paper's form of f_P).
  ASSERT_EQ(runTrj("-q make-mesh body --seed 777 --faces 500 --out " + (dir / "body.obj").string()).exitCode, 0);
  for (const char* model : {"", "njf.pt"}) {
    const fs::path out = dir / (std::string("out-") + (*model ? "njf" : "default"));
    std::string checkpoint = *model ? " --checkpoint " + (kModels / model).string() : "";
    RunResult r = runTrj("-q --threads 2 retarget --motion identity --frames 40 --mesh " + (dir / "body.obj").string() +
                         checkpoint + " --out " + out.string());
    ASSERT_EQ(r.exitCode, 0) << r.err;
    nlohmann::json summary = nlohmann::json::parse(std::ifstream((out / "body" / "summary.json").string()));
    if (!*model) EXPECT_NE(summary.at("checkpoint").get<std::string>().find("models/general/trj.pt"), std::string::npos);
    Mesh rest = readObj((dir / "body.obj").string());
    PointCache pc = readPc2((out / "body" / "animation.pc2").string());
    ASSERT_EQ(pc.frames.size(), 40u);
    double worst = 0;
    for (const Vertices& X : pc.frames) worst = std::max(worst, centredError(X, rest.V));
    // The acceptance bound of the identity evaluation set is 1 cm (the shipped model
    // gives 0.1 cm on the test bodies, models/general/metrics.md).
    EXPECT_LT(worst, 0.01) << (*model ? model : "trj.pt") << ": the rest pose moved the mesh by " << worst * 100 << " cm";
  }
}

// A mesh or motion too large for the memory left is refused before the work starts,
// with its estimated size: one line, exit 3, no output (not an out-of-memory kill).
// TRJ_MEMORY_LIMIT_MB stands in for a small machine.
TEST(GeneralModel, WorkTooLargeForMemoryIsRefusedUpFrontWithItsEstimate) {
  auto dir = tempDir("cli-memory");
  const std::string mesh = (dir / "body.obj").string();
  ASSERT_EQ(runTrj("-q make-mesh body --faces 2000 --out " + mesh).exitCode, 0);
  ::setenv("TRJ_MEMORY_LIMIT_MB", "20", 1);
  RunResult r = runTrj("-q --log-level warn --threads 1 retarget --motion walk --frames 4 --mesh " + mesh + " --out " + (dir / "out").string());
  ::unsetenv("TRJ_MEMORY_LIMIT_MB");
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find(mesh + ": needs about "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" MB to retarget its 2032 faces, but only 20.0 MB is available"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / "body"));

  // A built-in motion of a billion frames: about 8 kB a frame.
  r = runTrj("-q --log-level warn --threads 1 retarget --motion walk --frames 1000000000 --mesh " + mesh + " --out " + (dir / "long").string());
  EXPECT_EQ(r.exitCode, 3) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("walk: needs about 8.00 TB for 1000000000 frames of motion"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "long" / "body"));

  // With the limit raised past the estimate, the same mesh retargets.
  ::setenv("TRJ_MEMORY_LIMIT_MB", "200", 1);
  r = runTrj("-q --threads 1 retarget --motion walk --frames 4 --mesh " + mesh + " --out " + (dir / "out").string());
  ::unsetenv("TRJ_MEMORY_LIMIT_MB");
  EXPECT_EQ(r.exitCode, 0) << r.err;
}
