// The general model shipped in models/general/ (scripts/train-general.sh): trj
// retarget uses it when no checkpoint is given, and it keeps the rest pose: the
// identity motion on a body it never saw comes out as the input mesh.
#include <gtest/gtest.h>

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
