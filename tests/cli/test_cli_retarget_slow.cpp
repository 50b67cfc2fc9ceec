// trj retarget and trj eval from the command line, with a tiny model trained in the
// test: hard target meshes (several components, holes, non-manifold and degenerate
// faces, unreferenced vertices, extreme scales, a non-humanoid shape) animate
// without a NaN and keep the input's vertex count and units; malformed targets give
// one stderr line, exit code 2 and no output; every motion source retargets; PC2
// has Blender's layout; trj eval writes its tables and contact sheets.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "support/files.hpp"
#include "support/gltf.hpp"
#include "support/meshes.hpp"
#include "support/motions.hpp"
#include "support/run.hpp"
#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/io/bvh.hpp"
#include "trj/io/gltf.hpp"
#include "trj/io/image.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every regular file below `dir` (none if it does not exist).
std::vector<fs::path> filesBelow(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file()) out.push_back(it->path());
  return out;
}

// A built-in dataset and a model trained on it for two steps through the CLI.
// Returns the checkpoint. `method`: trj or njf.
std::string tinyModel(const fs::path& dir, const std::string& dataset, const std::string& method) {
  std::string tc = writeTextFile(dir / ("train-" + method + ".json"), R"({"data": {"dataset": ")" + dataset + R"("},
      "model": {"method": ")" + method + R"(", "posing_hidden": [32], "residual_hidden": [16], "window": 8,
                "features": {"face_mlp": [16], "face_out": 8, "wks_eigenpairs": 12, "wks_energies": 8}},
      "max_steps": 2, "wks_cache": false})");
  fs::path run = dir / ("run-" + method);
  RunResult r = runTrj("-q --threads 1 train --config " + tc + " --out " + run.string(), 300);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return (run / "checkpoints" / "latest.pt").string();
}

std::string tinyDatasetCli(const fs::path& dir, int testSubjects, const std::string& categories) {
  std::string ds = writeTextFile(dir / "ds.json", R"({"builtin": {"faces": 500, "train_subjects": 1, "test_subjects": )" +
                                                  std::to_string(testSubjects) + R"(, "categories": )" + categories +
                                                  R"(, "frames": 16}})");
  fs::path data = dir / "data";
  RunResult r = runTrj("-q --threads 1 make-dataset --config " + ds + " --out " + data.string(), 300);
  EXPECT_EQ(r.exitCode, 0) << r.err;
  return data.string();
}

// ---- target meshes --------------------------------------------------------------

Mesh translated(Mesh m, double x, double y, double z) {
  m.V.rowwise() += Eigen::RowVector3d(x, y, z);
  return m;
}
Mesh scaled(Mesh m, double sx, double sy, double sz) {
  m.V.col(0) *= sx;
  m.V.col(1) *= sy;
  m.V.col(2) *= sz;
  return m;
}
// A body-like upright ellipsoid, 2 units tall.
Mesh capsuleLike() { return scaled(icosphere(2), 0.3, 1.0, 0.2); }

// Torus lying in the XZ plane: major radius 1, minor 0.25 (genus 1, not a body).
Mesh torus(int nu, int nv) {
  Mesh m;
  m.V.resize(nu * nv, 3);
  m.F.resize(2 * nu * nv, 3);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      m.V.row(i * nv + j) << (1 + 0.25 * std::cos(v)) * std::cos(u), 0.25 * std::sin(v),
          (1 + 0.25 * std::cos(v)) * std::sin(u);
    }
  int f = 0;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      int a = i * nv + j, b = ((i + 1) % nu) * nv + j, c = ((i + 1) % nu) * nv + (j + 1) % nv, d = i * nv + (j + 1) % nv;
      m.F.row(f++) << a, d, c;
      m.F.row(f++) << a, c, b;
    }
  return m;
}

// Faces whose centroid satisfies `drop` are removed (vertices kept in place).
template <class Pred>
Mesh withoutFaces(const Mesh& m, Pred drop) {
  std::vector<int> keep;
  for (int f = 0; f < m.numFaces(); ++f) {
    Eigen::RowVector3d c = (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))) / 3.0;
    if (!drop(c)) keep.push_back(f);
  }
  Mesh out;
  out.V = m.V;
  out.F.resize(Eigen::Index(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) out.F.row(Eigen::Index(i)) = m.F.row(keep[i]);
  return out;
}

// Appends vertices and faces to a mesh (indices into the grown vertex list).
Mesh grown(Mesh m, const std::vector<Eigen::RowVector3d>& verts, const std::vector<Eigen::RowVector3i>& faces) {
  const Eigen::Index v0 = m.V.rows(), f0 = m.F.rows();
  m.V.conservativeResize(v0 + Eigen::Index(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.V.row(v0 + Eigen::Index(i)) = verts[i];
  m.F.conservativeResize(f0 + Eigen::Index(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) m.F.row(f0 + Eigen::Index(i)) = faces[i];
  return m;
}

struct Target {
  std::string name;
  Mesh mesh;
  std::string warning;  // a word summary.json's warnings must contain ("" for none expected)
};

std::vector<Target> hardTargets() {
  std::vector<Target> t;
  t.push_back({"components",
               concat({capsuleLike(), translated(scaled(icosphere(1), 0.2, 0.2, 0.2), 0.6, 0.5, 0),
                       translated(scaled(icosphere(1), 0.2, 0.2, 0.2), -0.6, 0.5, 0), translated(grid(4), -0.5, -1.2, 0.4)}),
               "connected components"});
  // Two holes: a cap cut off the top and a band cut out of the side.
  t.push_back({"holes",
               withoutFaces(capsuleLike(), [](const Eigen::RowVector3d& c) { return c.y() > 0.85 || (c.x() > 0.2 && std::abs(c.y()) < 0.2); }),
               "holes"});
  {
    // A fin: two extra faces on one edge of the sphere make it a three-face
    // (non-manifold) edge, and another pair makes a second one.
    Mesh m = capsuleLike();
    int a = m.F(0, 0), b = m.F(0, 1), c = m.F(7, 0), d = m.F(7, 1);
    Eigen::RowVector3d p = 0.5 * (m.V.row(a) + m.V.row(b)) * 1.4, q = 0.5 * (m.V.row(c) + m.V.row(d)) * 1.4;
    int n = m.numVertices();
    t.push_back({"nonmanifold", grown(m, {p, q}, {{a, b, n}, {c, d, n + 1}}), "non-manifold"});
  }
  {
    // Degenerate faces: a repeated index, and a zero-area face on three collinear
    // new vertices (exact in the OBJ text) that no other face uses; an unreferenced
    // vertex beside the surface; and a sliver onto an edge's midpoint, which the
    // OBJ's 9 digits leave about 1e-9 thick: not degenerate, but hard on the solve.
    Mesh m = capsuleLike();
    int a = m.F(3, 0), b = m.F(3, 1), n = m.numVertices();
    Eigen::RowVector3d mid = 0.5 * (m.V.row(a) + m.V.row(b));
    t.push_back({"degenerate",
                 grown(m, {{0.125, 0.25, 0}, {0.125, 0.5, 0}, {0.125, 0.75, 0}, {0.375, 0.25, 0}, mid},
                       {{a, a, b}, {n, n + 1, n + 2}, {a, b, n + 4}}),
                 "removed 2 degenerate faces, 0 duplicate faces, 4 unreferenced vertices"});
  }
  {
    Mesh big = capsuleLike();
    big.V *= 1e4;
    t.push_back({"huge", big, "scaled by"});
    Mesh small = capsuleLike();
    small.V *= 1e-4;
    t.push_back({"tiny", small, "scaled by"});
  }
  {
    // Twenty small closed tetrahedra on the body (buttons): more components than
    // the Laplacian eigenpairs WKS asks for, so all of those eigenvalues are zero.
    std::vector<Mesh> parts = {capsuleLike()};
    for (int k = 0; k < 20; ++k) {
      Mesh tet;
      tet.V.resize(4, 3);
      tet.V << 0, 0, 0, 0.02, 0, 0, 0, 0.02, 0, 0, 0, 0.02;
      tet.F.resize(4, 3);
      tet.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
      parts.push_back(translated(tet, 0.32, -0.8 + 0.08 * k, 0));
    }
    t.push_back({"buttons", concat(parts), "21 connected components"});
  }
  {
    // Not welded (as STL conversions are): every face its own component until trj's
    // weld (retarget/target_mesh.hpp) joins the corners back into one surface.
    Mesh m = capsuleLike(), u;
    u.V.resize(3 * m.numFaces(), 3);
    u.F.resize(m.numFaces(), 3);
    for (int f = 0; f < m.numFaces(); ++f)
      for (int c = 0; c < 3; ++c) u.V.row(3 * f + c) = m.V.row(m.F(f, c)), u.F(f, c) = 3 * f + c;
    t.push_back({"unwelded", u, "welded 798 vertices onto others at the same place"});
  }
  {
    // Two closed cones touching at their apex: a non-manifold (bow-tie) vertex.
    const int n = 12;
    Mesh m;
    m.V.resize(1 + 2 * (n + 1), 3);
    m.F.resize(4 * n, 3);
    m.V.row(0) << 0, 0, 0;
    int f = 0;
    for (int s : {1, -1}) {
      int base = s > 0 ? 1 : n + 2, centre = base + n;
      for (int i = 0; i < n; ++i) m.V.row(base + i) << 0.3 * std::cos(2 * M_PI * i / n), s, 0.3 * std::sin(2 * M_PI * i / n);
      m.V.row(centre) << 0, s, 0;
      for (int i = 0; i < n; ++i) {
        int a = base + i, b = base + (i + 1) % n;
        if (s > 0) m.F.row(f++) << 0, b, a, m.F.row(f++) << centre, a, b;
        else m.F.row(f++) << 0, a, b, m.F.row(f++) << centre, b, a;
      }
    }
    t.push_back({"bowtie", m, "1 non-manifold vertices"});
  }
  t.push_back({"torus", torus(24, 10), ""});
  return t;
}

// Everything a retarget output folder must hold for `input` animated over `frames`.
void checkOutputs(const fs::path& dir, const Mesh& input, int frames, const std::string& warning) {
  SCOPED_TRACE(dir.string());
  ASSERT_TRUE(fs::exists(dir / "summary.json"));
  nlohmann::json s = nlohmann::json::parse(slurp(dir / "summary.json"));
  EXPECT_EQ(s.at("vertices").get<int>(), input.numVertices());
  EXPECT_EQ(s.at("frames").get<int>(), frames);
  ASSERT_TRUE(s.at("warnings").is_array());
  if (!warning.empty()) {
    bool found = false;
    for (const auto& w : s["warnings"]) found = found || w.get<std::string>().find(warning) != std::string::npos;
    EXPECT_TRUE(found) << "no warning with '" << warning << "' in " << s["warnings"].dump();
  }
  for (const auto& b : s.at("betas")) EXPECT_TRUE(std::isfinite(b.get<double>()));

  PointCache pc = readPc2((dir / "animation.pc2").string());  // rejects NaN and wrong sizes
  ASSERT_EQ(pc.numPoints(), input.numVertices());
  ASSERT_EQ(pc.numSamples(), frames);
  for (const auto& X : pc.frames) ASSERT_TRUE(X.allFinite());
  // The input's units and placement: the first frame is about as tall as the input
  // and overlaps its bounding box region (the motion starts near the rest place).
  auto height = [](const Vertices& V) { return V.col(1).maxCoeff() - V.col(1).minCoeff(); };
  double h0 = height(input.V), h1 = height(pc.frames[0]);
  EXPECT_GT(h1, 0.5 * h0);
  EXPECT_LT(h1, 2.0 * h0);
  Eigen::RowVector3d c0 = 0.5 * (input.V.colwise().minCoeff() + input.V.colwise().maxCoeff());
  Eigen::RowVector3d c1 = 0.5 * (pc.frames[0].colwise().minCoeff() + pc.frames[0].colwise().maxCoeff());
  double extent = (input.V.colwise().maxCoeff() - input.V.colwise().minCoeff()).norm();
  EXPECT_LT((c1 - c0).norm(), extent) << "first frame centre " << c1 << ", input's " << c0;

  // The .glb validates structurally (header, chunks, accessors within views, counts)
  // and shows the same frames as the point cache.
  GlbAnimation glb((dir / "animation.glb").string());
  const GltfSummary& g = glb.summary();
  EXPECT_EQ(g.version, "2.0");
  EXPECT_EQ(g.numVertices, input.numVertices());
  EXPECT_EQ(g.numFaces, input.numFaces());
  EXPECT_EQ(int(g.keyTimes.size()), frames > 1 ? frames : 0);  // one frame: a still, no animation
  int targets = 0;
  for (int n : g.targetsPerMesh) targets += n;
  EXPECT_EQ(targets, frames + int(g.targetsPerMesh.size()) - 1);  // chunks share their boundary frame
  EXPECT_EQ(g.fileBytes, fs::file_size(dir / "animation.glb"));
  double fps = s.at("fps").get<double>();
  for (int t : {0, frames / 2, frames - 1}) {
    GlbFrame f = glb.frameAt(t / fps);
    ASSERT_EQ(f.V.rows(), input.numVertices());
    double tol = 1e-5 * pc.frames[size_t(t)].cwiseAbs().maxCoeff();  // float32 data, relative to the mesh's size
    EXPECT_LT((f.V - pc.frames[size_t(t)]).cwiseAbs().maxCoeff(), tol) << "frame " << t;
  }
  for (const auto& f : filesBelow(dir)) EXPECT_EQ(f.filename().string().find(".tmp"), std::string::npos) << f;
}

// Blender's Mesh Cache reads the header as 12 signature bytes, int32 version,
// int32 points, float32 start, float32 rate, int32 samples, then float32 xyz.
void checkPc2Layout(const fs::path& path, int points, int samples) {
  std::string b = slurp(path);
  ASSERT_GE(b.size(), 32u);
  EXPECT_EQ(std::memcmp(b.data(), "POINTCACHE2\0", 12), 0);
  int32_t version, numPoints, numSamples;
  float start, rate;
  std::memcpy(&version, b.data() + 12, 4);
  std::memcpy(&numPoints, b.data() + 16, 4);
  std::memcpy(&start, b.data() + 20, 4);
  std::memcpy(&rate, b.data() + 24, 4);
  std::memcpy(&numSamples, b.data() + 28, 4);
  EXPECT_EQ(version, 1);
  EXPECT_EQ(numPoints, points);
  EXPECT_EQ(start, 0.0f);
  EXPECT_EQ(rate, 1.0f);
  EXPECT_EQ(numSamples, samples);
  EXPECT_EQ(b.size(), 32u + 12u * size_t(points) * size_t(samples));
}

// A CMU-like BVH walk: the 31 joints of the 3ds Max release's conversion (names the
// shipped joint map knows), Z Y X rotation channels, 41 frames at 60 fps.
Bvh cmuLikeClip() {
  Bvh clip;
  struct J {
    const char* name;
    const char* parent;
    double x, y, z;
  };
  const std::vector<J> joints = {
      {"Hips", nullptr, 0, 0, 0},          {"LHipJoint", "Hips", 0, 0, 0},       {"LeftHip", "LHipJoint", 1.6, -1.6, 0.7},
      {"LeftKnee", "LeftHip", 0, -7.3, 0},  {"LeftAnkle", "LeftKnee", 0, -6.9, 0}, {"LeftToe", "LeftAnkle", 0, -0.4, 2.2},
      {"RHipJoint", "Hips", 0, 0, 0},       {"RightHip", "RHipJoint", -1.6, -1.6, 0.7}, {"RightKnee", "RightHip", 0, -7.3, 0},
      {"RightAnkle", "RightKnee", 0, -6.9, 0}, {"RightToe", "RightAnkle", 0, -0.4, 2.2}, {"lowerback", "Hips", 0, 0, 0},
      {"Chest", "lowerback", 0, 2.0, 0},    {"Chest2", "Chest", 0, 2.0, 0},         {"lowerneck", "Chest2", 0, 0, 0},
      {"Neck", "lowerneck", 0, 1.6, 0.1},   {"Head", "Neck", 0, 1.6, 0},            {"LeftCollar", "Chest2", 0, 0, 0},
      {"LeftShoulder", "LeftCollar", 3.0, 1.5, 0}, {"LeftElbow", "LeftShoulder", 4.3, 0, 0}, {"LeftWrist", "LeftElbow", 3.3, 0, 0},
      {"lhand", "LeftWrist", 0, 0, 0},      {"LFingers", "lhand", 0.7, 0, 0},       {"LThumb", "lhand", 0.5, 0, 0.5},
      {"RightCollar", "Chest2", 0, 0, 0},   {"RightShoulder", "RightCollar", -3.0, 1.5, 0}, {"RightElbow", "RightShoulder", -4.3, 0, 0},
      {"RightWrist", "RightElbow", -3.3, 0, 0}, {"rhand", "RightWrist", 0, 0, 0},   {"RFingers", "rhand", -0.7, 0, 0},
      {"RThumb", "rhand", -0.5, 0, 0.5}};
  EXPECT_EQ(joints.size(), 31u);
  int column = 0;
  for (const auto& j : joints) {
    BvhJoint b;
    b.name = j.name;
    b.parent = j.parent ? clip.find(j.parent) : -1;
    b.offset = Eigen::Vector3d(j.x, j.y, j.z);
    if (!j.parent) b.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    for (auto c : {BvhChannel::Zrotation, BvhChannel::Yrotation, BvhChannel::Xrotation}) b.channels.push_back(c);
    b.firstChannel = column;
    column += int(b.channels.size());
    clip.joints.push_back(b);
  }
  for (auto& j : clip.joints) {  // end sites on the leaves
    bool leaf = true;
    for (const auto& k : clip.joints) leaf = leaf && (k.parent < 0 || clip.joints[size_t(k.parent)].name != j.name);
    if (leaf) j.endSites.push_back(Eigen::Vector3d(0, 0.5, 0));
  }
  clip.frameTime = 1.0 / 60;
  clip.frames = RowMatrixXd::Zero(41, column);
  for (int t = 0; t < 41; ++t) {
    double s = std::sin(2 * M_PI * t / 40.0);
    clip.frames(t, 0) = 0.1 * t;      // forward travel
    clip.frames(t, 1) = 17.0;         // hip height, file units
    auto rot = [&](const char* name, int axis, double degrees) {
      clip.frames(t, clip.joints[size_t(clip.find(name))].firstChannel + (name == std::string("Hips") ? 3 : 0) + axis) = degrees;
    };
    rot("LeftHip", 2, 25 * s);  // X rotation (third channel)
    rot("RightHip", 2, -25 * s);
    rot("LeftKnee", 2, 20 * (1 + s));
    rot("RightKnee", 2, 20 * (1 - s));
    rot("LeftShoulder", 0, -60);  // arms down from the T-pose, as CMU's rest pose is not
    rot("RightShoulder", 0, 60);
  }
  clip.source = "walk.bvh";
  return clip;
}

class CliRetarget : public ::testing::Test {
 protected:
  fs::path dir;
  std::string checkpoint;
  void SetUp() override {
    dir = tempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::string data = tinyDatasetCli(dir, 0, R"(["walk"])");
    checkpoint = tinyModel(dir, data, "trj");
    ASSERT_TRUE(fs::exists(checkpoint));
  }
  RunResult retarget(const std::string& args) {
    return runTrj("-q --threads 1 retarget --checkpoint " + checkpoint + " " + args, 300);
  }
};

}  // namespace

TEST_F(CliRetarget, HardTargetsAnimateWithoutNaNInTheInputsUnits) {
  std::vector<Target> targets = hardTargets();
  std::string meshes;
  for (const auto& t : targets) {
    writeObj((dir / (t.name + ".obj")).string(), t.mesh);
    meshes += " --mesh " + (dir / (t.name + ".obj")).string();
  }
  const int frames = 20;
  RunResult r = retarget("--motion walk --frames " + std::to_string(frames) + meshes + " --out " + (dir / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  for (const auto& t : targets) {
    checkOutputs(dir / "out" / t.name, t.mesh, frames, t.warning);
    checkPc2Layout(dir / "out" / t.name / "animation.pc2", t.mesh.numVertices(), frames);
  }
  // The warnings also reach the log (stderr) without -q's silencing them.
  EXPECT_NE(r.err.find("components"), std::string::npos) << r.err;

  // A one-frame motion.
  r = retarget("--frames 1 --mesh " + (dir / "degenerate.obj").string() + " --out " + (dir / "one").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(dir / "one" / "degenerate", targets[3].mesh, 1, "");
}

TEST_F(CliRetarget, MalformedTargetsGiveOneLineExit2AndNoOutput) {
  Mesh allDegenerate;
  allDegenerate.V.resize(4, 3);
  allDegenerate.V << 0, 0, 0, 1, 1, 0, 2, 2, 0, 0, 1, 0;
  allDegenerate.F.resize(2, 3);
  allDegenerate.F << 0, 1, 2, 3, 3, 0;  // collinear; repeated index
  writeObj((dir / "degenerate_only.obj").string(), allDegenerate);
  writeTextFile(dir / "empty.obj", "");
  writeTextFile(dir / "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  Mesh flat = grid(3);  // in the XZ plane: no height in Y
  flat.V.col(2) = flat.V.col(1);
  flat.V.col(1).setZero();
  writeObj((dir / "flat.obj").string(), flat);
  for (std::string name : {"degenerate_only", "empty", "nan", "missing", "flat"}) {
    fs::path out = dir / ("out-" + name);
    RunResult r = retarget("--frames 8 --mesh " + (dir / (name + ".obj")).string() + " --out " + out.string());
    EXPECT_EQ(r.exitCode, 2) << name << ": " << r.err;
    EXPECT_EQ(r.errLines(), 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(name + ".obj"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out / name)) << name;
    EXPECT_TRUE(filesBelow(out).empty()) << name;
  }
  // A good mesh before a bad one: the good one's outputs are complete, the bad
  // one has no folder, and the run fails.
  Mesh good = capsuleLike();
  writeObj((dir / "a_good.obj").string(), good);
  fs::path out = dir / "out-mixed";
  RunResult r = retarget("--frames 8 --mesh " + (dir / "a_good.obj").string() + " --mesh " + (dir / "nan.obj").string() +
                         " --out " + out.string());
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("nan.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "nan"));
  checkOutputs(out / "a_good", good, 8, "");
}

TEST_F(CliRetarget, EveryMotionSourceRetargets) {
  Mesh m = capsuleLike();
  std::string mesh = (dir / "body.obj").string();
  writeObj(mesh, m);

  // Built-in, by name and with the prefix.
  RunResult r = retarget("--motion walk --frames 12 --mesh " + mesh + " --out " + (dir / "walk").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(dir / "walk" / "body", m, 12, "");
  r = retarget("--motion builtin:jump --frames 9 --mesh " + mesh + " --out " + (dir / "jump").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(dir / "jump" / "body", m, 9, "");

  // AMASS: a procedural walk at 60 fps on SMPL-H, Z up, as AMASS stores it.
  // Resampled to the training rate (30 fps): 31 frames over 0.5 s -> 16 frames.
  saveAmass(amassWalk(31, 60), (dir / "clip_poses.npz").string());
  r = retarget("--motion " + (dir / "clip_poses.npz").string() + " --mesh " + mesh + " --out " + (dir / "amass").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(dir / "amass" / "body", m, 16, "");
  // --frames cuts a file's motion.
  r = retarget("--motion " + (dir / "clip_poses.npz").string() + " --frames 5 --mesh " + mesh + " --out " +
               (dir / "amass5").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(dir / "amass5" / "body", m, 5, "");

  // BVH: a CMU-like clip through the shipped joint map, 60 fps -> 30 fps.
  Bvh clip = cmuLikeClip();
  writeBvh((dir / "walk.bvh").string(), clip);
  r = retarget("--motion " + (dir / "walk.bvh").string() + " --mesh " + mesh + " --out " + (dir / "bvh").string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(dir / "bvh" / "body", m, 21, "");
}

// An earlier result is never replaced by accident (a 70-frame animation.pc2 once
// became a 20-frame one, exit 0): exit 1 naming the mesh's folder, the earlier
// files untouched; --overwrite replaces the folder whole (no OBJ sequence of the
// earlier run left beside the new PC2), and no staging folder is left.
TEST_F(CliRetarget, AnEarlierResultIsReplacedOnlyWithOverwrite) {
  Mesh m = capsuleLike();
  const std::string mesh = (dir / "body.obj").string();
  writeObj(mesh, m);
  const fs::path out = dir / "out";
  RunResult r = retarget("--motion walk --frames 14 --obj-seq --mesh " + mesh + " --out " + out.string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(out / "body", m, 14, "");
  const std::string before = slurp(out / "body" / "animation.pc2");

  r = retarget("--motion walk --frames 6 --mesh " + mesh + " --out " + out.string());
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find((out / "body").string() + ": holds an earlier result of this mesh (pass --overwrite"),
            std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "body" / "animation.pc2"), before);
  EXPECT_EQ(readPc2((out / "body" / "animation.pc2").string()).numSamples(), 14);

  r = retarget("--motion walk --frames 6 --overwrite --mesh " + mesh + " --out " + out.string());
  ASSERT_EQ(r.exitCode, 0) << r.err;
  checkOutputs(out / "body", m, 6, "");
  EXPECT_FALSE(fs::exists(out / "body" / "obj")) << "the earlier run's OBJ sequence was left behind";
  for (const auto& e : fs::directory_iterator(out)) EXPECT_EQ(e.path().filename(), "body") << "left in --out";
}

// --jobs: several meshes at once give what one at a time gives (to float rounding:
// the products run on another thread count), every mesh's outputs are complete,
// and a bad mesh among them still gives one line, exit 2 and no folder of its own.
TEST_F(CliRetarget, JobsGiveWhatOneAtATimeGives) {
  std::vector<Mesh> meshes{capsuleLike(), torus(12, 8), scaled(capsuleLike(), 2.0, 1.5, 1.0), icosphere(2),
                           translated(capsuleLike(), 1.0, 2.0, 3.0)};
  std::string args;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const fs::path p = dir / ("m" + std::to_string(i) + ".obj");
    writeObj(p.string(), meshes[i]);
    args += " --mesh " + p.string();
  }
  const std::string common = " retarget --checkpoint " + checkpoint + " --motion walk --frames 12" + args;
  RunResult one = runTrj("-q --threads 1" + common + " --out " + (dir / "one").string(), 300);
  ASSERT_EQ(one.exitCode, 0) << one.err;
  RunResult two = runTrj("-q --threads 2" + common + " --jobs 2 --out " + (dir / "two").string(), 300);
  ASSERT_EQ(two.exitCode, 0) << two.err;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const std::string name = "m" + std::to_string(i);
    checkOutputs(dir / "two" / name, meshes[i], 12, "");
    PointCache a = readPc2((dir / "one" / name / "animation.pc2").string());
    PointCache b = readPc2((dir / "two" / name / "animation.pc2").string());
    ASSERT_EQ(a.frames.size(), b.frames.size());
    const double size = (meshes[i].V.colwise().maxCoeff() - meshes[i].V.colwise().minCoeff()).maxCoeff();
    double worst = 0;
    for (size_t t = 0; t < a.frames.size(); ++t) worst = std::max(worst, (a.frames[t] - b.frames[t]).cwiseAbs().maxCoeff());
    EXPECT_LE(worst, 1e-5 * size) << name;
  }
  writeTextFile(dir / "nan.obj", "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
  RunResult bad = runTrj("-q --threads 2" + common + " --mesh " + (dir / "nan.obj").string() + " --jobs 2 --out " +
                             (dir / "bad").string(),
                         300);
  EXPECT_EQ(bad.exitCode, 2) << bad.err;
  // The good meshes' log lines (-q silences bars, not the log), then one error line.
  size_t errors = 0;
  for (size_t p = bad.err.find("error:"); p != std::string::npos; p = bad.err.find("error:", p + 1)) ++errors;
  EXPECT_EQ(errors, 1u) << bad.err;
  EXPECT_NE(bad.err.find("nan.obj:2: non-finite"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "bad" / "nan"));
}

TEST_F(CliRetarget, BadMotionsGiveOneLineAndExit2) {
  std::string mesh = (dir / "body.obj").string();
  writeObj(mesh, capsuleLike());
  writeBvh((dir / "walk.bvh").string(), cmuLikeClip());
  RunResult r;
  // A joint map the clip does not fit names the map.
  std::string badMap = writeTextFile(dir / "bad_map.json", R"({"scale": 0.05, "up": "y", "joints": {"pelvis": "Pelvis"}})");
  r = retarget("--motion " + (dir / "walk.bvh").string() + " --joint-map " + badMap + " --mesh " + mesh + " --out " +
               (dir / "bvh-bad").string());
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("bad_map.json"), std::string::npos) << r.err;
  EXPECT_TRUE(filesBelow(dir / "bvh-bad").empty());

  // Unknown motions list the valid names.
  for (std::string spec : {"wakl", "builtin:wakl"}) {
    r = retarget("--motion " + spec + " --mesh " + mesh + " --out " + (dir / "unknown").string());
    EXPECT_EQ(r.exitCode, 2) << r.err;
    EXPECT_EQ(r.errLines(), 1) << r.err;
    for (const auto& n : proceduralMotionNames()) EXPECT_NE(r.err.find(n), std::string::npos) << n << ": " << r.err;
    EXPECT_TRUE(filesBelow(dir / "unknown").empty());
  }
  // A motion file that does not exist.
  r = retarget("--motion " + (dir / "nope.npz").string() + " --mesh " + mesh + " --out " + (dir / "unknown").string());
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("nope.npz"), std::string::npos) << r.err;
}

TEST(CliEval, TablesAndContactSheetsForTwoMethods) {
  auto dir = tempDir("cli-eval");
  std::string data = tinyDatasetCli(dir, 1, R"(["walk", "jump"])");
  std::string trjCk = tinyModel(dir, data, "trj"), njfCk = tinyModel(dir, data, "njf");
  fs::path out = dir / "eval";
  RunResult r = runTrj("-q --threads 1 eval --dataset " + data + " --checkpoint " + trjCk + " --checkpoint " + njfCk +
                           " --set preview_size=64 --out " + out.string(),
                       300);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::string md = slurp(out / "metrics.md");
  for (std::string needle : {"TRJ", "NJF(M_t)", "walk", "jump"}) {
    EXPECT_NE(md.find(needle), std::string::npos) << needle;
    EXPECT_NE(r.out.find(needle), std::string::npos) << needle;  // printed too
  }
  // metrics.csv: a row per method and category (and "all"), numbers finite.
  std::istringstream csv(slurp(out / "metrics.csv"));
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("method,category,sequences,frames,l2v_cm,l2j,l2n_deg", 0), 0u) << header;
  std::set<std::pair<std::string, std::string>> rows;
  for (std::string line; std::getline(csv, line);) {
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    ASSERT_GE(cells.size(), 8u) << line;
    rows.insert({cells[0], cells[1]});
    if (cells[1] != "all") {  // the test split: one held-out subject, one 16-frame sequence per category
      EXPECT_EQ(cells[2], "1") << line;
      EXPECT_EQ(cells[3], "16") << line;
    }
    for (size_t i = 2; i < cells.size(); ++i) {
      if (cells[i].empty()) continue;  // an undefined value (e.g. a jitter ratio with no motion)
      char* end = nullptr;
      double v = std::strtod(cells[i].c_str(), &end);
      EXPECT_EQ(*end, '\0') << line;
      EXPECT_TRUE(std::isfinite(v)) << line;
    }
    for (size_t i = 4; i <= 6; ++i) EXPECT_FALSE(cells[i].empty()) << "L2 columns are always defined: " << line;
  }
  for (std::string m : {"TRJ", "NJF(M_t)"})
    for (std::string c : {"walk", "jump", "all"}) EXPECT_TRUE(rows.count({m, c})) << m << " " << c;
  EXPECT_TRUE(fs::exists(out / "drift.csv"));
  EXPECT_NE(slurp(out / "drift.csv").find("TRJ"), std::string::npos);
  for (std::string c : {"walk", "jump"}) {
    Image sheet = readImage((out / "preview" / c / "contact_sheet.png").string());
    EXPECT_GE(sheet.width, 64) << c;
    EXPECT_GE(sheet.height, 64) << c;
  }
  for (const auto& f : filesBelow(out)) EXPECT_EQ(f.filename().string().find(".tmp"), std::string::npos) << f;
  // Evaluating into the same folder again: refused (exit 1) unless --overwrite.
  const std::string evalArgs = "-q --threads 1 eval --dataset " + data + " --checkpoint " + njfCk +
                               " --set preview=false --out " + out.string();
  r = runTrj(evalArgs, 300);
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find(out.string() + ": holds an earlier evaluation (metrics.md, metrics.csv, drift.md, drift.csv, preview)"),
            std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "metrics.md"), md);
  r = runTrj(evalArgs + " --overwrite", 300);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(slurp(out / "metrics.md").find("TRJ"), std::string::npos) << "replaced by the NJF-only table";
  EXPECT_FALSE(fs::exists(out / "preview")) << "the earlier previews were left beside a table without them";

  // The ablation rows: TRJ without its residual, and with beta' predicted from the
  // mesh as a user's mesh gets it; NJF(M_t) reads no betas and gets neither.
  r = runTrj("-q --threads 1 eval --dataset " + data + " --checkpoint " + trjCk + " --checkpoint " + njfCk +
                 " --set preview=false --set posing_only=true --set predicted_betas=true --out " + (dir / "ablations").string(),
             300);
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const std::string ablations = slurp(dir / "ablations" / "metrics.csv");
  for (std::string row : {"\nTRJ (J^P only),all,", "\nTRJ (predicted betas),all,", "\nNJF(M_t),all,"})
    EXPECT_NE(ablations.find(row), std::string::npos) << row << "\n" << ablations;
  EXPECT_EQ(ablations.find("NJF(M_t) (predicted betas)"), std::string::npos) << ablations;
  EXPECT_EQ(ablations.find("NJF(M_t) (J^P only)"), std::string::npos) << ablations;

  // A split with no sequences, and a checkpoint that does not exist: one line, exit 2.
  r = runTrj("-q --threads 1 eval --dataset " + data + " --checkpoint " + trjCk + " --set split=validation --out " +
             (dir / "eval2").string());
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("validation"), std::string::npos) << r.err;
  r = runTrj("-q --threads 1 eval --dataset " + data + " --checkpoint " + (dir / "none.pt").string() + " --out " +
             (dir / "eval2").string());
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_EQ(r.errLines(), 1) << r.err;
  EXPECT_NE(r.err.find("none.pt"), std::string::npos) << r.err;
}
