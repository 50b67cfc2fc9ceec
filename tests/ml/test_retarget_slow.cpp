// Retargeting with a tiny model trained in the test: the target-mesh preparation is
// exactly invertible, motion sources land on the training skeleton, the library's
// outputs agree with each other, a model that produces NaN leaves no file behind,
// and peak memory does not grow with the motion's length.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "support/datasets.hpp"
#include "support/meshes.hpp"
#include "support/motions.hpp"
#include "support/tiny_configs.hpp"
#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/config/json_config.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"
#include "trj/nn/runtime.hpp"
#include "trj/retarget/motion_source.hpp"
#include "trj/retarget/retarget.hpp"
#include "trj/retarget/target_mesh.hpp"
#include "trj/train/checkpoint.hpp"
#include "trj/train/trainer.hpp"

extern char** environ;

using namespace trj;
using namespace trj::test;
namespace fs = std::filesystem;

namespace {

// The tiny model of the CLI tests, trained for two steps.
std::string tinyCheckpoint(const fs::path& dir) {
  std::string data = tinyDataset((dir / "data").string(), {"walk"}, 16, 1, 0);
  TrainConfig c = parseConfig<TrainConfig>(tinyTrainJson("trj", 2, 8), "tinyTrainJson");
  c.data.dataset = data;
  TrainOptions o;
  o.runDir = (dir / "run").string();
  o.overwrite = true;
  o.progress = false;
  o.plot = false;
  train(c, o);
  return (dir / "run" / "checkpoints" / "latest.pt").string();
}

Mesh scaled(Mesh m, double sx, double sy, double sz) {
  m.V.col(0) *= sx;
  m.V.col(1) *= sy;
  m.V.col(2) *= sz;
  return m;
}
Mesh capsuleLike(int level = 2) { return scaled(icosphere(level), 0.3, 1.0, 0.2); }

// A body-like ellipsoid plus two small spheres (minor components), a degenerate
// face, and an unreferenced vertex (the last one).
Mesh awkward() {
  Mesh a = capsuleLike(), s = scaled(icosphere(1), 0.15, 0.15, 0.15);
  Mesh left = s, right = s;
  left.V.rowwise() += Eigen::RowVector3d(0.5, 0.6, 0);
  right.V.rowwise() += Eigen::RowVector3d(-0.5, 0.6, 0);
  Mesh m = concat({a, left, right});
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  m.V.conservativeResize(nv + 1, 3);
  m.V.row(nv) << 0.36, 0.1, 0.0;
  m.F.conservativeResize(nf + 1, 3);
  m.F.row(nf) << m.F(0, 0), m.F(0, 0), m.F(0, 1);
  return m;
}

const Eigen::RowVector3d kTrainLo(-0.35, 0.0, -0.15), kTrainHi(0.35, 1.7, 0.2);

int nearestOther(const Mesh& m, int v, const std::vector<bool>& skip) {
  int best = -1;
  double d = 1e300;
  for (int i = 0; i < m.numVertices(); ++i)
    if (i != v && !skip[size_t(i)] && (m.V.row(i) - m.V.row(v)).squaredNorm() < d)
      d = (m.V.row(i) - m.V.row(v)).squaredNorm(), best = i;
  return best;
}

}  // namespace

// ---- target meshes ---------------------------------------------------------------

TEST(TargetMesh, PreparationIsExactlyUndoneAtEveryScale) {
  for (double unit : {1.0, 1e4, 1e-4}) {
    SCOPED_TRACE("scale " + std::to_string(unit));
    Mesh input = awkward();
    input.V *= unit;
    TargetMesh t = prepareTargetMesh(input, "awkward.obj", kTrainLo, kTrainHi);
    ASSERT_EQ(t.original.numVertices(), input.numVertices());
    ASSERT_EQ(int(t.preparedIndex.size()), input.numVertices());
    EXPECT_EQ(t.prepared.numFaces(), input.numFaces() - 1);  // the degenerate face is gone
    EXPECT_EQ(t.prepared.numVertices(), input.numVertices() - 1);  // and the unreferenced vertex
    EXPECT_EQ(t.preparedIndex.back(), -1);
    ASSERT_TRUE(t.prepared.V.allFinite());
    // Normalised to the training bodies: same height, same floor, same centre in X and Z.
    Eigen::RowVector3d lo = t.prepared.V.colwise().minCoeff(), hi = t.prepared.V.colwise().maxCoeff();
    EXPECT_NEAR(hi.y() - lo.y(), 1.7, 1e-9);
    EXPECT_NEAR(lo.y(), 0.0, 1e-9);
    EXPECT_NEAR(0.5 * (lo.x() + hi.x()), 0.0, 1e-9);
    EXPECT_NEAR(0.5 * (lo.z() + hi.z()), 0.025, 1e-9);
    EXPECT_NEAR(t.scale * unit, 1.7 / (input.V.col(1).maxCoeff() - input.V.col(1).minCoeff()) * unit, 1e-9 * t.scale * unit);
    bool warned = false, componentsWarned = false;
    for (const auto& w : t.warnings) warned |= w.find("repaired") != std::string::npos,
                                     componentsWarned |= w.find("3 connected components") != std::string::npos;
    EXPECT_TRUE(warned);
    EXPECT_TRUE(componentsWarned);

    // The rest pose, centred per component as the solve returns it, is placed back
    // exactly at rest, and restored exactly to the input (unreferenced vertex included).
    Vertices centred = t.prepared.V;
    int count = *std::max_element(t.component.begin(), t.component.end()) + 1;
    EXPECT_EQ(count, 3);
    for (int c = 0; c < count; ++c) {
      Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
      int n = 0;
      for (int v = 0; v < centred.rows(); ++v)
        if (t.component[size_t(v)] == c) mean += centred.row(v), ++n;
      mean /= n;
      for (int v = 0; v < centred.rows(); ++v)
        if (t.component[size_t(v)] == c) centred.row(v) -= mean;
    }
    Vertices placed = t.place(centred);
    EXPECT_LT((placed - t.prepared.V).cwiseAbs().maxCoeff(), 1e-12);
    Vertices restored = t.restore(placed);
    ASSERT_EQ(restored.rows(), input.numVertices());
    EXPECT_LT((restored - input.V).cwiseAbs().maxCoeff(), 1e-12 * unit);

    // A translation d in prepared space is d / scale for every output vertex.
    Eigen::RowVector3d d(0.1, -0.2, 0.3);
    Vertices moved = t.restore(t.prepared.V.rowwise() + d);
    for (int v = 0; v < input.numVertices(); ++v)
      ASSERT_LT((moved.row(v) - input.V.row(v) - d / t.scale).norm(), 1e-9 * unit) << v;
  }
}

// ---- motion sources --------------------------------------------------------------

namespace {
MotionSourceOptions sourceOptions(int frames = 0) {
  MotionSourceOptions o;
  o.skeleton = smplSkeleton();
  o.restJoints = proceduralReferenceBody().joints;
  o.fps = 30;
  o.frames = frames;
  return o;
}
}  // namespace

TEST(MotionSource, AmassFileGivesBackTheMotionItWasWrittenFrom) {
  auto dir = tempDir("motion-amass");
  Motion walk;
  const Motion amass = amassWalk(31, 60, &walk);
  for (bool compressed : {false, true}) {
    std::string path = (dir / (compressed ? "c.npz" : "u.npz")).string();
    saveAmass(amass, path, compressed);
    Motion m = loadSourceMotion(path, sourceOptions());
    // On SMPL's tree, Y up, at 30 fps: frame k is the source's frame 2k.
    EXPECT_EQ(m.skeleton.parents, smplSkeleton().parents);
    ASSERT_EQ(m.numFrames(), 16);
    EXPECT_DOUBLE_EQ(m.fps, 30);
    for (int k = 0; k < 16; ++k) {
      EXPECT_LT((m.poses.row(k).head(66) - walk.poses.row(2 * k).head(66)).cwiseAbs().maxCoeff(), 1e-6) << k;
      EXPECT_LT(m.poses.row(k).tail(6).cwiseAbs().maxCoeff(), 1e-12) << "SMPL's hands stay zero";
      EXPECT_LT((m.trans.row(k) - walk.trans.row(2 * k)).cwiseAbs().maxCoeff(), 1e-6) << k;
    }
    EXPECT_EQ(loadSourceMotion(path, sourceOptions(5)).numFrames(), 5);  // cut
  }
}

TEST(MotionSource, BuiltinNamesAndErrors) {
  Motion w = loadSourceMotion("walk", sourceOptions(40));
  EXPECT_EQ(w.numFrames(), 40);
  EXPECT_EQ(w.skeleton.parents, smplSkeleton().parents);
  EXPECT_EQ(loadSourceMotion("builtin:run", sourceOptions()).numFrames(), 150);  // the default length
  for (std::string bad : {"wakl", "builtin:wakl", "clip.txt"}) {
    try {
      loadSourceMotion(bad, sourceOptions());
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      std::string msg = e.what();
      for (const auto& n : proceduralMotionNames()) EXPECT_NE(msg.find(n), std::string::npos) << bad << ": " << msg;
    }
  }
  EXPECT_THROW(loadSourceMotion("/no/such/clip.npz", sourceOptions()), InputError);
  EXPECT_THROW(loadSourceMotion("/no/such/clip.bvh", sourceOptions()), InputError);
}

// ---- the library's retarget ------------------------------------------------------

TEST(Retarget, OutputsAgreeAndUnreferencedVerticesFollowTheirNeighbour) {
  setThreadCount(1);
  auto dir = tempDir("retarget-lib");
  std::string ck = tinyCheckpoint(dir);
  Mesh input = awkward();
  writeObj((dir / "awkward.obj").string(), input);
  RetargetConfig c;
  c.checkpoint = ck;
  c.motion = "jumping_jacks";
  c.frames = 13;
  c.meshes = {(dir / "awk*.obj").string()};  // a glob
  c.out = (dir / "out").string();
  c.wks_cache = false;
  c.outputs.obj_sequence = true;
  c.outputs.preview = true;
  c.outputs.preview_frames = 3;
  c.outputs.preview_size = 64;
  std::vector<nlohmann::json> summaries = retarget(c, false);
  ASSERT_EQ(summaries.size(), 1u);
  const nlohmann::json& s = summaries[0];
  EXPECT_EQ(s["frames"], 13);
  EXPECT_EQ(s["vertices"], input.numVertices());
  EXPECT_EQ(s["betas_source"], "predicted");
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(dir / "out" / "awkward" / "summary.json")), s);

  PointCache pc = readPc2((dir / "out" / "awkward" / "animation.pc2").string());
  ASSERT_EQ(pc.numSamples(), 13);
  ASSERT_EQ(pc.numPoints(), input.numVertices());
  // The unreferenced vertex (the last) moves as its nearest used vertex does.
  const int u = input.numVertices() - 1;
  std::vector<bool> skip(size_t(input.numVertices()), false);
  skip[size_t(u)] = true;
  const int j = nearestOther(input, u, skip);
  bool moved = false;
  for (int t = 0; t < 13; ++t) {
    const Vertices& X = pc.frames[size_t(t)];
    EXPECT_LT(((X.row(u) - input.V.row(u)) - (X.row(j) - input.V.row(j))).norm(), 1e-5) << t;
    moved |= (X.row(j) - input.V.row(j)).norm() > 1e-3;
    // Every OBJ frame holds the point cache's frame (float32 there, %.9g here).
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.obj", t);
    Mesh f = readObj((dir / "out" / "awkward" / "obj" / name).string());
    ASSERT_EQ(f.numVertices(), input.numVertices());
    EXPECT_EQ(f.F, input.F);
    EXPECT_LT((f.V - X).cwiseAbs().maxCoeff(), 1e-5) << t;
  }
  EXPECT_TRUE(moved) << "the motion moved nothing: the check above proves nothing";
  EXPECT_FALSE(fs::exists(dir / "out" / "awkward" / "obj" / "frame_00013.obj"));
  EXPECT_TRUE(fs::exists(dir / "out" / "awkward" / "preview" / "contact_sheet.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "awkward" / "preview" / "preview.gif"));

  // The other placements and no global motion are finite too, and fixed betas are used.
  c.global_motion = false;
  c.translation = "centroid";
  c.betas = std::vector<double>(16, 0.5);
  c.outputs = {};
  c.out = (dir / "out2").string();
  summaries = retarget(c, false);
  EXPECT_EQ(summaries[0]["betas_source"], "config");
  PointCache pc2 = readPc2((dir / "out2" / "awkward" / "animation.pc2").string());
  ASSERT_EQ(pc2.numSamples(), 13);
  for (const auto& X : pc2.frames) ASSERT_TRUE(X.allFinite());
}

TEST(Retarget, AModelThatProducesNaNLeavesNoFileBehind) {
  setThreadCount(1);
  auto dir = tempDir("retarget-nan");
  std::string ck = tinyCheckpoint(dir);
  LoadedCheckpoint loaded = loadCheckpoint(ck);
  {
    torch::NoGradGuard g;
    for (auto& p : loaded.model->parameters()) p.fill_(std::numeric_limits<float>::quiet_NaN());
  }
  std::string bad = (dir / "nan.pt").string();
  saveCheckpoint(bad, loaded.model, nullptr, loaded.meta, loaded.tensors);
  writeObj((dir / "body.obj").string(), capsuleLike());
  RetargetConfig c;
  c.checkpoint = bad;
  c.frames = 20;
  c.meshes = {(dir / "body.obj").string()};
  c.out = (dir / "out").string();
  c.wks_cache = false;
  c.outputs.obj_sequence = true;
  EXPECT_THROW(retarget(c, false), RuntimeFailure);
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir / "out", ec); !ec && it != fs::recursive_directory_iterator(); ++it)
    EXPECT_FALSE(it->is_regular_file()) << "left behind: " << it->path();
}

// ---- memory ------------------------------------------------------------------------

namespace {
struct ChildRun {
  int exitCode = -1;
  long peakKiB = 0;  // ru_maxrss of the child
  double seconds = 0;
  std::string err;
};

// Runs `argv` (argv[0] a path) as a child process and reports its peak resident
// set size from wait4's rusage (the kernel's own high-water mark, VmHWM).
ChildRun runChild(const std::vector<std::string>& args, const fs::path& errFile, int timeoutSeconds = 600) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, errFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ChildRun r;
  pid_t pid = -1;
  auto t0 = std::chrono::steady_clock::now();
  int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return r;
  int status = 0;
  struct rusage ru {};
  for (;;) {
    pid_t w = ::wait4(pid, &status, WNOHANG, &ru);
    if (w == pid) break;
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(timeoutSeconds)) {
      ::kill(pid, SIGKILL);
      ::wait4(pid, &status, 0, &ru);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.peakKiB = ru.ru_maxrss;
  std::ifstream in(errFile);
  std::stringstream ss;
  ss << in.rdbuf();
  r.err = ss.str();
  return r;
}
}  // namespace

TEST(Retarget, PeakMemoryDoesNotGrowWithTheMotionLength) {
  ASSERT_TRUE(fs::exists(TRJ_BINARY)) << "build the trj target first: " << TRJ_BINARY;
  setThreadCount(1);
  auto dir = tempDir("retarget-memory");
  std::string ck = tinyCheckpoint(dir);
  // 2562 vertices: a frame is 61 KiB as doubles, 30 KiB as float32, so keeping
  // 3000 frames in memory in any form would add far more than the 20 % allowed.
  Mesh m = capsuleLike(4);
  writeObj((dir / "body.obj").string(), m);
  long peak[2] = {0, 0};
  const int frames[2] = {300, 3000};
  for (int i = 0; i < 2; ++i) {
    fs::path out = dir / ("out" + std::to_string(frames[i]));
    ChildRun r = runChild({TRJ_BINARY, "-q", "--threads", "1", "retarget", "--checkpoint", ck, "--motion", "walk",
                           "--frames", std::to_string(frames[i]), "--mesh", (dir / "body.obj").string(), "--out",
                           out.string(), "--set", "wks_cache=false"},
                          dir / "err.txt");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    peak[i] = r.peakKiB;
    // Proof that the run did the work: the full point cache is on disk.
    EXPECT_EQ(fs::file_size(out / "body" / "animation.pc2"), 32u + 12u * size_t(m.numVertices()) * size_t(frames[i]));
    std::printf("retarget %d frames of a %d-vertex mesh: peak RSS %.1f MiB, %.1f s\n", frames[i], m.numVertices(),
                r.peakKiB / 1024.0, r.seconds);
  }
  const double allFramesAsFloat = 2700.0 * m.numVertices() * 12 / 1024;  // KiB
  std::printf("peak(3000) / peak(300) = %.3f; keeping the extra 2700 frames as float32 would add %.1f MiB\n",
              double(peak[1]) / double(peak[0]), allFramesAsFloat / 1024);
  EXPECT_GT(allFramesAsFloat, 0.2 * peak[0]) << "the mesh is too small for the bound to detect frames kept in memory";
  EXPECT_LE(double(peak[1]), 1.2 * double(peak[0]));
}
