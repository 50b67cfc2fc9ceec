// trj retarget on the meshes users have (io/mesh_import.hpp, retarget/target_mesh.hpp),
// with the shipped general model: an OBJ split along a seam is welded (its split
// vertices move together, and the result is the unsplit mesh's), and a Z-up FBX in
// centimetres comes out in its own frame and units, the same motion as the Y-up OBJ.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>

#include "support/assimp_scenes.hpp"
#include "support/meshes.hpp"
#include "support/run.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/geometry/weld.hpp"
#include "trj/io/mesh_import.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

/// `m` cut along the plane x = 0: every vertex a face on the x > 0 side shares with
/// one on the other side is duplicated (appended), and the x > 0 faces use the copy,
/// as an exporter splits vertices along a UV seam. Returns the pairs (original, copy).
std::vector<std::pair<int, int>> cutSeam(Mesh& m) {
  const int n = m.numVertices();
  std::vector<int> sideOf(size_t(m.numFaces()));
  std::vector<int> usedLeft(size_t(n), 0), usedRight(size_t(n), 0);
  for (int f = 0; f < m.numFaces(); ++f) {
    const double cx = (m.V(m.F(f, 0), 0) + m.V(m.F(f, 1), 0) + m.V(m.F(f, 2), 0)) / 3;
    sideOf[size_t(f)] = cx > 0;
    for (int j = 0; j < 3; ++j) (cx > 0 ? usedRight : usedLeft)[size_t(m.F(f, j))] = 1;
  }
  std::vector<int> copyOf(size_t(n), -1);
  std::vector<std::pair<int, int>> pairs;
  std::vector<Eigen::RowVector3d> extra;
  for (int v = 0; v < n; ++v)
    if (usedLeft[size_t(v)] && usedRight[size_t(v)]) {
      copyOf[size_t(v)] = n + int(extra.size());
      pairs.push_back({v, copyOf[size_t(v)]});
      extra.push_back(m.V.row(v));
    }
  for (int f = 0; f < m.numFaces(); ++f)
    if (sideOf[size_t(f)])
      for (int j = 0; j < 3; ++j)
        if (copyOf[size_t(m.F(f, j))] >= 0) m.F(f, j) = copyOf[size_t(m.F(f, j))];
  m.V.conservativeResize(n + Eigen::Index(extra.size()), 3);
  for (size_t k = 0; k < extra.size(); ++k) m.V.row(n + Eigen::Index(k)) = extra[k];
  return pairs;
}

RunResult retargetOne(const fs::path& mesh, const fs::path& out, const std::string& extra = "") {
  return runTrj("-q --threads 2 retarget --motion walk --frames 12 --mesh " + mesh.string() + " --out " + out.string() + " " + extra);
}

}  // namespace

TEST(CliMeshFormats, AnObjSplitAlongASeamIsWeldedAndItsSplitVerticesMoveTogether) {
  auto dir = tempDir("cli-mesh-seams");
  ASSERT_EQ(runTrj("-q make-mesh body --seed 5 --faces 500 --out " + (dir / "body.obj").string()).exitCode, 0);
  Mesh seamed = readObj((dir / "body.obj").string());
  const int n = seamed.numVertices();
  const auto pairs = cutSeam(seamed);
  ASSERT_GT(pairs.size(), 10u);
  writeObj((dir / "seamed.obj").string(), seamed);

  RunResult r = retargetOne(dir / "body.obj", dir / "out");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  r = retargetOne(dir / "seamed.obj", dir / "out");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const PointCache whole = readPc2((dir / "out" / "body" / "animation.pc2").string());
  const PointCache split = readPc2((dir / "out" / "seamed" / "animation.pc2").string());
  ASSERT_EQ(split.numPoints(), seamed.numVertices());  // the input's vertex count
  ASSERT_EQ(split.frames.size(), 12u);
  double gap = 0, fromWhole = 0;
  for (size_t t = 0; t < split.frames.size(); ++t) {
    for (const auto& [a, b] : pairs) gap = std::max(gap, (split.frames[t].row(a) - split.frames[t].row(b)).norm());
    fromWhole = std::max(fromWhole, (split.frames[t].topRows(n) - whole.frames[t]).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(gap, 1e-6) << "welded duplicates drifted apart";
  EXPECT_LT(fromWhole, 1e-6) << "the welded mesh is the unsplit one: the same motion";
  const auto summary = nlohmann::json::parse(readFile((dir / "out" / "seamed" / "summary.json").string()));
  EXPECT_EQ(summary.at("input").at("welded_vertices").get<size_t>(), pairs.size());
  EXPECT_EQ(summary.at("vertices").get<int>(), seamed.numVertices());

  // Without the weld the seam opens: the two halves are separate components.
  r = retargetOne(dir / "seamed.obj", dir / "nowweld", "--set mesh.weld_tolerance=-1");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const PointCache open = readPc2((dir / "nowweld" / "seamed" / "animation.pc2").string());
  double openGap = 0;
  for (const auto& f : open.frames)
    for (const auto& [a, b] : pairs) openGap = std::max(openGap, (f.row(a) - f.row(b)).norm());
  EXPECT_GT(openGap, 1e-3) << "the seam should open without welding (what the weld is for)";
}

TEST(CliMeshFormats, AZUpFbxInCentimetresComesOutInItsOwnFrameLikeTheYUpObj) {
  auto dir = tempDir("cli-mesh-fbx");
  ASSERT_EQ(runTrj("-q make-mesh body --seed 5 --faces 500 --out " + (dir / "body.obj").string()).exitCode, 0);
  const Mesh body = readObj((dir / "body.obj").string());
  // The body in 3ds Max's frame: Z up, centimetres. File = (x, -z, y) * 100 of Y up.
  Mesh zUp = body;
  for (int v = 0; v < body.numVertices(); ++v) zUp.V.row(v) = 100.0 * Eigen::RowVector3d(body.V(v, 0), -body.V(v, 2), body.V(v, 1));
  ASSERT_EQ(exportScene(*sceneOf({{"Body", zUp}}), "fbxa", dir / "y.fbx"), "");
  std::string text = readFile((dir / "y.fbx").string());
  text = std::regex_replace(text, std::regex(R"(P: "UpAxis", "int", "Integer", "", 1)"), R"(P: "UpAxis", "int", "Integer", "", 2)");
  writeFileAtomic((dir / "body_max.fbx").string(), text);  // UnitScaleFactor 1: centimetres

  ASSERT_EQ(retargetOne(dir / "body.obj", dir / "out").exitCode, 0);
  RunResult r = retargetOne(dir / "body_max.fbx", dir / "out", "--preview");
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto summary = nlohmann::json::parse(readFile((dir / "out" / "body_max" / "summary.json").string()));
  const auto& in = summary.at("input");
  EXPECT_EQ(in.at("format"), "FBX");
  EXPECT_EQ(in.at("up_axis"), "+z");
  EXPECT_EQ(in.at("turned_y_up"), true);
  EXPECT_DOUBLE_EQ(in.at("metres_per_unit").get<double>(), 0.01);
  EXPECT_NE(in.at("units").get<std::string>().find("centimetres (FBX UnitScaleFactor 1)"), std::string::npos);
  // FBX comes per face corner: 3 vertices a triangle, welded back to the body's.
  EXPECT_EQ(summary.at("vertices").get<int>(), 3 * body.numFaces());
  EXPECT_EQ(in.at("welded_vertices").get<int>(), 3 * body.numFaces() - body.numVertices());
  EXPECT_TRUE(fs::exists(dir / "out" / "body_max" / "preview" / "contact_sheet.png"));

  // Frame for frame, corner for corner, the FBX's output in its own frame is the
  // OBJ's output turned Z up and in centimetres (float storage: 1e-4 m).
  const PointCache obj = readPc2((dir / "out" / "body" / "animation.pc2").string());
  const PointCache fbx = readPc2((dir / "out" / "body_max" / "animation.pc2").string());
  ASSERT_EQ(fbx.frames.size(), obj.frames.size());
  double worst = 0;
  for (size_t t = 0; t < obj.frames.size(); ++t)
    for (int f = 0; f < body.numFaces(); ++f)
      for (int j = 0; j < 3; ++j) {
        const Eigen::RowVector3d y = obj.frames[t].row(body.F(f, j));
        const Eigen::RowVector3d expect = 100.0 * Eigen::RowVector3d(y.x(), -y.z(), y.y());
        worst = std::max(worst, (fbx.frames[t].row(3 * f + j) - expect).norm() / 100.0);
      }
  EXPECT_LT(worst, 1e-4) << "metres";
  // animation.glb is Y up and in metres: its rest mesh is the body as made.
  const ImportedMesh glb = readMesh((dir / "out" / "body_max" / "animation.glb").string());
  const Weld welded = weldVertices(glb.mesh, 1e-6);
  ASSERT_EQ(welded.mesh.numVertices(), body.numVertices());
  double far = 0;
  for (int v = 0; v < welded.mesh.numVertices(); ++v) {
    double best = 1e300;
    for (int u = 0; u < body.numVertices(); ++u) best = std::min(best, (welded.mesh.V.row(v) - body.V.row(u)).norm());
    far = std::max(far, best);
  }
  EXPECT_LT(far, 1e-5) << "metres";
}
