// Reading the meshes users have (io/mesh_import.hpp) and welding their split
// vertices (geometry/weld.hpp): each format on files the test writes with assimp's
// exporters (OFF by hand: assimp writes none), FBX units and up axes, scene graphs of
// several meshes, rigs, overrides and malformed files; ../shared/data/meshes/* when
// present.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>

#include "support/assimp_scenes.hpp"
#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/data/file_info.hpp"
#include "trj/geometry/weld.hpp"
#include "trj/io/mesh_import.hpp"
#include "trj/io/obj.hpp"

namespace fs = std::filesystem;
using namespace trj;
using namespace trj::test;

namespace {

/// The largest distance from a vertex of `a` to the nearest vertex of `b`.
double hausdorffOneWay(const Vertices& a, const Vertices& b) {
  double worst = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    double best = 1e300;
    for (Eigen::Index j = 0; j < b.rows(); ++j) best = std::min(best, (a.row(i) - b.row(j)).norm());
    worst = std::max(worst, best);
  }
  return worst;
}

std::string refusal(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MeshImport, EveryFormatReadsBackTheSurfaceItWasWritten) {
  const fs::path dir = tempDir("mesh_import_formats");
  const Mesh ico = icosphere(1);  // 42 vertices, 80 faces
  auto scene = sceneOf({{"ball", ico}});
  struct Case {
    const char* id;
    const char* file;
    const char* format;
  };
  for (const Case& c : {Case{"ply", "a.ply", "PLY"}, Case{"plyb", "b.ply", "PLY"}, Case{"stl", "a.stl", "STL"},
                        Case{"stlb", "b.stl", "STL"}, Case{"gltf2", "a.gltf", "glTF"}, Case{"glb2", "a.glb", "glTF"},
                        Case{"collada", "a.dae", "Collada"}, Case{"fbxa", "a.fbx", "FBX"}, Case{"obj", "a.obj", "OBJ"}}) {
    SCOPED_TRACE(c.file);
    ASSERT_EQ(exportScene(*scene, c.id, dir / c.file), "");
    const ImportedMesh m = readMesh((dir / c.file).string());
    EXPECT_EQ(m.format, c.format);
    EXPECT_EQ(m.mesh.numFaces(), 80);
    // Split per corner by some formats (STL, Collada, FBX): welding gives the 42 back.
    const Weld w = weldVertices(m.mesh, 1e-6);
    EXPECT_EQ(w.mesh.numVertices(), 42);
    EXPECT_LT(hausdorffOneWay(w.mesh.V, ico.V), 1e-6);
    EXPECT_LT(hausdorffOneWay(ico.V, w.mesh.V), 1e-6);
    EXPECT_EQ(m.meshesUsed.size(), 1u);
    EXPECT_TRUE(m.notes.empty()) << m.notes.front();
    EXPECT_TRUE(m.toYUp.isIdentity());
  }
  // PLY and glTF keep the file's vertex order (the PC2 a user applies relies on it).
  for (const char* f : {"a.ply", "b.ply", "a.glb"}) EXPECT_LT((readMesh((dir / f).string()).mesh.V - ico.V).cwiseAbs().maxCoeff(), 1e-6) << f;
  // OFF, which assimp reads but does not write.
  {
    std::ofstream off(dir / "a.off");
    off << "OFF\n# a comment\n" << ico.numVertices() << " " << ico.numFaces() << " 0\n";
    off.precision(9);
    for (int v = 0; v < ico.numVertices(); ++v) off << ico.V(v, 0) << " " << ico.V(v, 1) << " " << ico.V(v, 2) << "\n";
    for (int f = 0; f < ico.numFaces(); ++f) off << "3 " << ico.F(f, 0) << " " << ico.F(f, 1) << " " << ico.F(f, 2) << "\n";
  }
  const ImportedMesh off = readMesh((dir / "a.off").string());
  EXPECT_EQ(off.format, "OFF");
  EXPECT_EQ(off.mesh.numFaces(), 80);
  EXPECT_EQ(weldVertices(off.mesh, 0).mesh.numVertices(), 42);
  // What the file states and what was assumed.
  EXPECT_TRUE(readMesh((dir / "a.ply").string()).unitsAssumed);
  EXPECT_NE(readMesh((dir / "a.ply").string()).units.find("assumed"), std::string::npos);
  const ImportedMesh gltf = readMesh((dir / "a.glb").string());
  EXPECT_FALSE(gltf.unitsAssumed);
  EXPECT_FALSE(gltf.upAxisAssumed);
  EXPECT_EQ(gltf.metresPerUnit, 1.0);
}

TEST(MeshImport, FbxUnitsAndUpAxisAreReadFromItsGlobalSettings) {
  const fs::path dir = tempDir("mesh_import_fbx");
  Mesh tall = icosphere(1);
  tall.V.col(2) *= 3.0;  // tall along Z: a Z-up character
  ASSERT_EQ(exportScene(*sceneOf({{"body", tall}}), "fbxa", dir / "y.fbx"), "");
  // 3ds Max's frame: Z up, inches (2.54 cm a unit).
  std::string text = readFile((dir / "y.fbx").string());
  text = std::regex_replace(text, std::regex(R"(P: "UpAxis", "int", "Integer", "", 1)"), R"(P: "UpAxis", "int", "Integer", "", 2)");
  text = std::regex_replace(text, std::regex(R"(P: "UnitScaleFactor", "double", "Number", "", 1)"),
                            R"(P: "UnitScaleFactor", "double", "Number", "", 2.54)");
  writeFileAtomic((dir / "z.fbx").string(), text);
  const ImportedMesh m = readMesh((dir / "z.fbx").string());
  EXPECT_FALSE(m.unitsAssumed);
  EXPECT_NEAR(m.metresPerUnit, 0.0254, 1e-9);
  EXPECT_NE(m.units.find("inches (FBX UnitScaleFactor 2.54)"), std::string::npos) << m.units;
  EXPECT_EQ(m.upAxis, "+z");
  EXPECT_FALSE(m.upAxisAssumed);
  // The mesh stays in the file's coordinates; toYUp turns it Y up (tall along Y).
  EXPECT_LT(hausdorffOneWay(weldVertices(m.mesh, 1e-6).mesh.V, tall.V), 1e-5);
  const Vertices up = m.mesh.V * m.toYUp.transpose();
  const Eigen::RowVector3d extent = up.colwise().maxCoeff() - up.colwise().minCoeff();
  EXPECT_GT(extent.y(), 2.5 * extent.x());
  EXPECT_NEAR(m.toYUp.determinant(), 1.0, 1e-12);
  // Overrides win over the file.
  MeshImportOptions o;
  o.units = "cm";
  o.upAxis = "y";
  const ImportedMesh k = readMesh((dir / "z.fbx").string(), o);
  EXPECT_EQ(k.metresPerUnit, 0.01);
  EXPECT_EQ(k.upAxis, "+y");
  EXPECT_EQ(k.upAxisSource, "key 'mesh.up_axis'");
}

TEST(MeshImport, EveryUpAxisTurnsToYUpByARotation) {
  const fs::path dir = tempDir("mesh_import_axes");
  writeObj((dir / "m.obj").string(), icosphere(0));
  const std::vector<std::pair<std::string, Eigen::Vector3d>> axes{
      {"+y", {0, 1, 0}}, {"-y", {0, -1, 0}}, {"+z", {0, 0, 1}}, {"-z", {0, 0, -1}}, {"+x", {1, 0, 0}}, {"-x", {-1, 0, 0}}};
  for (const auto& [name, axis] : axes) {
    MeshImportOptions o;
    o.upAxis = name;
    const ImportedMesh m = readMesh((dir / "m.obj").string(), o);
    EXPECT_LT((m.toYUp * axis - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12) << name;
    EXPECT_LT((m.toYUp * m.toYUp.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12) << name;
    EXPECT_NEAR(m.toYUp.determinant(), 1.0, 1e-12) << name;
  }
}

TEST(MeshImport, ScenesOfSeveralMeshesAreMergedOrOneIsTakenByName) {
  const fs::path dir = tempDir("mesh_import_scene");
  const Mesh a = icosphere(1), b = icosphere(0);
  ASSERT_EQ(exportScene(*sceneOf({{"Body", a}, {"Eyes", b}}, {aiVector3D(0, 0, 0), aiVector3D(0, 5, 0)}), "glb2", dir / "s.glb"), "");
  const ImportedMesh all = readMesh((dir / "s.glb").string());
  EXPECT_EQ(all.mesh.numVertices(), a.numVertices() + b.numVertices());
  EXPECT_EQ(all.mesh.numFaces(), a.numFaces() + b.numFaces());
  ASSERT_EQ(all.meshesUsed.size(), 2u);
  EXPECT_EQ(all.meshesUsed[0], "Body: 42 vertices, 80 triangles");
  ASSERT_FALSE(all.notes.empty());
  EXPECT_NE(all.notes[0].find("merged 2 meshes"), std::string::npos);
  // The node's transform is applied: the second mesh sits 5 up.
  EXPECT_NEAR(all.mesh.V.bottomRows(b.numVertices()).col(1).mean(), 5.0, 1e-5);
  MeshImportOptions o;
  o.name = "Eyes";
  const ImportedMesh eyes = readMesh((dir / "s.glb").string(), o);
  EXPECT_EQ(eyes.mesh.numVertices(), b.numVertices());
  EXPECT_TRUE(eyes.notes.empty());
  o.name = "Hat";
  EXPECT_NE(refusal([&] { readMesh((dir / "s.glb").string(), o); })
                .find("no mesh or node named 'Hat' with triangles (the file has 'Body', 'Eyes')"),
            std::string::npos);
}

TEST(MeshImport, ARigIsIgnoredAndSaidSo) {
  const fs::path dir = tempDir("mesh_import_rig");
  auto scene = sceneOf({{"skin", icosphere(1)}});
  aiMesh* m = scene->mMeshes[0];
  m->mNumBones = 1;
  m->mBones = new aiBone*[1];
  m->mBones[0] = new aiBone;
  m->mBones[0]->mName = "root_node";  // collada binds bones to nodes by name
  m->mBones[0]->mNumWeights = unsigned(m->mNumVertices);
  m->mBones[0]->mWeights = new aiVertexWeight[m->mNumVertices];
  for (unsigned v = 0; v < m->mNumVertices; ++v) m->mBones[0]->mWeights[v] = aiVertexWeight(v, 1.0f);
  scene->mRootNode->mName = "root_node";
  ASSERT_EQ(exportScene(*scene, "glb2", dir / "rig.glb"), "");
  const ImportedMesh r = readMesh((dir / "rig.glb").string());
  EXPECT_EQ(r.mesh.numFaces(), 80);
  bool said = false;
  for (const auto& n : r.notes) said |= n.find("skeleton and skinning weights") != std::string::npos;
  EXPECT_TRUE(said);
}

TEST(MeshImport, MalformedFilesAndBadOptionsAreRefusedByName) {
  const fs::path dir = tempDir("mesh_import_bad");
  auto write = [&](const std::string& name, const std::string& content) {
    writeFileAtomic((dir / name).string(), content);
    return (dir / name).string();
  };
  const std::string garbage = write("g.fbx", "Kaydara FBX Binary  \x00\x1a\x00 garbage garbage");
  EXPECT_EQ(refusal([&] { readMesh(garbage); }).rfind(garbage + ": cannot read it as FBX", 0), 0u);
  const std::string empty = write("e.ply", "");
  EXPECT_EQ(refusal([&] { readMesh(empty); }).rfind(empty + ":1: not a valid PLY header", 0), 0u);
  // trj reads PLY itself: assimp's reader loops forever on some malformed headers (a
  // property without a type: tests/data/fuzz/mesh/ply-property-without-type).
  const std::string untyped = write("u.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty 0.85\nend_header\n0 0 0\n");
  EXPECT_EQ(refusal([&] { readMesh(untyped); }), untyped + ":4: not a valid PLY header: 'property' needs a known type and a name");
  const std::string many = write("m.ply", "ply\nformat ascii 1.0\nelement vertex 999999999\nproperty float x\nend_header\n");
  EXPECT_NE(refusal([&] { readMesh(many); }).find("999999999 entries, more than the data's"), std::string::npos);
  const std::string longList = write("l.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                              "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                              "end_header\n0 0 0\n1 0 0\n0 1 0\n200 0 1 2\n");
  EXPECT_NE(refusal([&] { readMesh(longList); }).find("element 'face' entry 1: a list length of 200 items, more than the data holds"), std::string::npos)
      << refusal([&] { readMesh(longList); });
  const std::string badIndex = write("b.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                              "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                              "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  EXPECT_NE(refusal([&] { readMesh(badIndex); }).find("element 'face' entry 1 uses vertex 3"), std::string::npos);
  const std::string noEnd = write("n2.ply", "ply\nformat ascii 1.0\n");
  EXPECT_NE(refusal([&] { readMesh(noEnd); }).find("no end_header line"), std::string::npos);
  const std::string nan = write("n.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                         "end_header\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(refusal([&] { readMesh(nan); }).find("non-finite"), std::string::npos);
  const std::string points = write("p.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                            "property float z\nend_header\n0 0 0\n1 0 0\n");
  EXPECT_EQ(refusal([&] { readMesh(points); }).rfind(points + ": ", 0), 0u);
  const std::string bigIndex = write("i.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n");
  EXPECT_EQ(refusal([&] { readMesh(bigIndex); }), bigIndex + ":6: face 1 uses vertex '7', but the file has 3 vertices (counted from 0)");
  // trj reads OFF itself (assimp's reader crashes on some malformed files:
  // tests/data/fuzz/mesh/off-assimp-segv); the counts may share the header's line.
  const std::string oneLine = write("o.off", "OFF 3 1 0\n0 0 0 # a comment\n1 0 0\n0 1 0\n\n4 0 1 2 2 255 0 0\n");
  EXPECT_EQ(readMesh(oneLine).mesh.numFaces(), 2);
  const std::string huge = write("h.off", "OFF\n99999999 1 0\n0 0 0\n");
  EXPECT_NE(refusal([&] { readMesh(huge); }).find("more than the file holds"), std::string::npos);
  EXPECT_NE(refusal([&] { readMesh((dir / "x.3mf").string()); }).find("not a mesh file trj reads (.3mf; expected .obj, .fbx"),
            std::string::npos);
  EXPECT_NE(refusal([&] { readMesh((dir / "missing.glb").string()); }).find("no such file"), std::string::npos);
  writeObj((dir / "m.obj").string(), icosphere(0));
  MeshImportOptions o;
  o.units = "furlong";
  EXPECT_NE(refusal([&] { readMesh((dir / "m.obj").string(), o); }).find("key 'mesh.units': 'furlong'"), std::string::npos);
  o = {};
  o.upAxis = "w";
  EXPECT_NE(refusal([&] { readMesh((dir / "m.obj").string(), o); }).find("key 'mesh.up_axis': 'w'"), std::string::npos);
  o = {};
  o.name = "Body";
  EXPECT_NE(refusal([&] { readMesh((dir / "m.obj").string(), o); }).find("OBJ, PLY and OFF files are read as one mesh"), std::string::npos);
  // From memory, as the fuzzing harness reads.
  EXPECT_NE(refusal([&] { readMeshFromMemory("solid x\nendsolid x\n", ".stl", "mem.stl"); }).rfind("mem.stl: ", 0),
            std::string::npos);
}

TEST(MeshImport, AssimpRunsApartSoThatItsHangsAreAnErrorNamingTheFile) {
  // A Collada file on which assimp's reader does not finish (found by fuzzing; the
  // kept input's first byte picks the harness's format).
  const fs::path kept = fs::path(TRJ_SOURCE_DIR) / "tests" / "data" / "fuzz" / "mesh" / "dae-assimp-hangs";
  const std::string bytes = readFile(kept.string()).substr(1);
  ::setenv("TRJ_IMPORT_TIMEOUT", "2", 1);
  const auto t0 = std::chrono::steady_clock::now();
  const std::string why = refusal([&] { readMeshFromMemory(bytes, ".dae", "hang.dae"); });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::unsetenv("TRJ_IMPORT_TIMEOUT");
  EXPECT_EQ(why, "hang.dae: the Collada importer (assimp) did not finish in 2 s (TRJ_IMPORT_TIMEOUT); the file is malformed or too large");
  EXPECT_LT(seconds, 10);
}

TEST(Weld, JoinsCoincidentVerticesToTheFirstAndKeepsTheRestInOrder) {
  // Two triangles sharing an edge whose vertices are given twice, once 1e-9 apart.
  Mesh m;
  m.V.resize(6, 3);
  m.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 0, 1e-9, 0, 1, 0, 1, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 3, 5, 4;
  const Weld w = weldVertices(m, 1e-6);
  EXPECT_EQ(w.merged, 2);
  EXPECT_EQ(w.mesh.numVertices(), 4);
  EXPECT_EQ(w.map, (std::vector<int>{0, 1, 2, 1, 2, 3}));
  EXPECT_EQ(w.mesh.F.row(1), Eigen::RowVector3i(1, 3, 2));
  EXPECT_EQ(w.mesh.V.row(1), m.V.row(1));  // the first vertex's position
  // Exact only: the 1e-9 pair stays apart.
  EXPECT_EQ(weldVertices(m, 0).merged, 1);
  // A vertex within the tolerance of two kept ones joins the lower index, whatever cell it falls in.
  Mesh chain;
  chain.V.resize(4, 3);
  chain.V << 0, 0, 0, 0.8, 0, 0, 0.4, 0, 0, 0, 0.6, 0;  // diagonal 1: tolerance 0.5
  chain.F.resize(2, 3);
  chain.F << 0, 1, 3, 2, 1, 3;
  const Weld c = weldVertices(chain, 0.5);
  EXPECT_EQ(c.map, (std::vector<int>{0, 1, 0, 2}));
  EXPECT_THROW(weldVertices(m, -1), std::invalid_argument);
}

TEST(MeshImport, InfoDescribesEveryFormatWithWhatItAssumed) {
  const fs::path dir = tempDir("mesh_import_info");
  ASSERT_EQ(exportScene(*sceneOf({{"ball", icosphere(1)}}), "stl", dir / "ball.stl"), "");
  const nlohmann::json j = describeFile((dir / "ball.stl").string());
  EXPECT_EQ(j.at("kind"), "mesh");
  EXPECT_EQ(j.at("format"), "STL");
  EXPECT_EQ(j.at("coincident_vertices"), 3 * 80 - 42);  // one vertex per corner in STL
  EXPECT_NE(j.at("units").get<std::string>().find("assumed"), std::string::npos);
  EXPECT_NE(j.at("up_axis").get<std::string>().find("+y (assumed"), std::string::npos);
}

TEST(MeshImport, SharedMeshesReadWhenPresent) {
  const fs::path dir = fs::path(TRJ_SHARED_DATA) / "meshes";
  std::error_code ec;
  if (!fs::exists(dir, ec)) GTEST_SKIP() << dir << " is not there (only the project's own data is used then)";
  int read = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (std::find(meshFileExtensions().begin(), meshFileExtensions().end(), ext) == meshFileExtensions().end()) continue;
    const ImportedMesh m = readMesh(e.path().string());
    EXPECT_GT(m.mesh.numFaces(), 0) << e.path();
    if (ext == ".obj") EXPECT_EQ(m.mesh.numVertices(), readObj(e.path().string()).numVertices()) << e.path();
    ++read;
  }
  EXPECT_GT(read, 0);
}
