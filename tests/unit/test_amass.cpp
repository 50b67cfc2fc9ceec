// AMASS motion files and the motion operations: resampling, zeroing the root,
// changing the up axis.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <unistd.h>

#include "support/npy.hpp"
#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/rotation.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace fs = std::filesystem;
using namespace trj;

namespace {

fs::path tempDir() {
  fs::path d = fs::temp_directory_path() / ("trj_test_amass_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

/// A smooth analytic SMPL-H motion sampled at `fps` over `seconds`: every joint turns
/// about its own fixed axis with angle a_j + b_j sin(w_j t + c_j), the root also
/// travels.
Motion analyticMotion(double fps, double seconds, bool dmpls = true) {
  const int N = int(std::lround(seconds * fps)) + 1, J = 52;
  Motion m;
  m.skeleton = smplhSkeleton();
  m.fps = fps;
  m.name = "analytic";
  m.gender = "male";
  m.poses.resize(N, 3 * J);
  m.trans.resize(N, 3);
  if (dmpls) m.dmpls.resize(N, 8);
  m.betas = Eigen::VectorXd::LinSpaced(16, -1, 1);
  for (int i = 0; i < N; ++i) {
    double t = i / fps;
    for (int j = 0; j < J; ++j) {
      Eigen::Vector3d axis(std::sin(j + 1.0), std::cos(2.0 * j), 0.5 + 0.1 * j);
      axis.normalize();
      double angle = 0.3 + 0.1 * (j % 5) + 0.6 * std::sin((1.0 + 0.05 * j) * t + 0.3 * j);
      m.poses.row(i).segment<3>(3 * j) = (angle * axis).transpose();
    }
    m.trans.row(i) << 0.5 * t, 0.1 * std::sin(3 * t), 0.9 + 0.05 * std::cos(2 * t);
    if (dmpls)
      for (int d = 0; d < 8; ++d) m.dmpls(i, d) = std::sin(t + d);
  }
  return m;
}

double rotationDistance(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Matrix3d R = axisAngleToMatrix(a).transpose() * axisAngleToMatrix(b);
  return Eigen::AngleAxisd(R).angle();
}

NpzArchive amassArchive(int N) {
  NpzArchive a;
  std::vector<double> poses(size_t(N) * 156), trans(size_t(N) * 3), betas(16), dmpls(size_t(N) * 8);
  for (size_t i = 0; i < poses.size(); ++i) poses[i] = 0.001 * double(i % 997);
  for (size_t i = 0; i < trans.size(); ++i) trans[i] = 0.01 * double(i);
  for (size_t i = 0; i < betas.size(); ++i) betas[i] = 0.1 * double(i);
  for (size_t i = 0; i < dmpls.size(); ++i) dmpls[i] = -0.01 * double(i);
  a["poses"] = NpyArray::fromDoubles(poses, {N, 156});
  a["trans"] = NpyArray::fromDoubles(trans, {N, 3});
  a["betas"] = NpyArray::fromDoubles(betas, {16});
  a["dmpls"] = NpyArray::fromDoubles(dmpls, {N, 8});
  a["mocap_framerate"] = NpyArray::fromDoubles({120.0}, {});
  a["gender"] = NpyArray::fromString("female", true);
  return a;
}

}  // namespace

TEST(Amass, SaveLoadRoundTrip) {
  fs::path dir = tempDir();
  Motion m = analyticMotion(60, 1.0);
  for (bool compressed : {false, true}) {
    std::string path = (dir / (compressed ? "c.npz" : "s.npz")).string();
    saveAmass(m, path, compressed);
    Motion r = loadAmass(path);
    EXPECT_EQ(r.poses, m.poses);
    EXPECT_EQ(r.trans, m.trans);
    EXPECT_EQ(r.betas, m.betas);
    EXPECT_EQ(r.dmpls, m.dmpls);
    EXPECT_EQ(r.fps, 60.0);
    EXPECT_EQ(r.gender, "male");
    EXPECT_EQ(r.skeleton.names, smplhSkeleton().names);
    EXPECT_EQ(r.name, compressed ? "c" : "s");
    const NpzArchive raw = readNpz(path);
    EXPECT_EQ(raw.at("mocap_framerate").ndim(), 0);
    EXPECT_EQ(raw.at("gender").dtype, DType::unicode);
    EXPECT_EQ(raw.at("poses").shape, (std::vector<int64_t>{61, 156}));
  }
  // A motion without betas or dmpls gets 16 zero betas and no dmpls entry.
  Motion bare = analyticMotion(30, 0.5, false);
  bare.betas.resize(0);
  saveAmass(bare, (dir / "bare.npz").string());
  Motion r = loadAmass((dir / "bare.npz").string());
  EXPECT_EQ(r.betas, Eigen::VectorXd::Zero(16));
  EXPECT_EQ(r.dmpls.size(), 0);
  fs::remove_all(dir);
}

TEST(Amass, SmplMotionIsSavedInSmplhLayout) {
  fs::path dir = tempDir();
  Motion m;
  m.skeleton = smplSkeleton();
  m.poses = RowMatrixXd::Constant(4, 72, 0.25);
  m.trans = RowMatrixXd::Zero(4, 3);
  saveAmass(m, (dir / "smpl.npz").string());
  Motion r = loadAmass((dir / "smpl.npz").string());
  ASSERT_EQ(r.poses.cols(), 156);
  EXPECT_EQ(r.poses.leftCols(66), m.poses.leftCols(66));
  EXPECT_EQ(r.poses.rightCols(90), RowMatrixXd::Zero(4, 90));
  Motion odd = m;
  odd.skeleton.parents.assign(24, 0);
  odd.skeleton.parents[0] = -1;
  EXPECT_THROW(saveAmass(odd, (dir / "odd.npz").string()), InputError);
  fs::remove_all(dir);
}

TEST(Amass, ReadsEverySpelling) {
  fs::path dir = tempDir();
  std::string path = (dir / "v.npz").string();
  const NpzArchive base = amassArchive(5);
  struct Variant {
    std::string rateKey;
    NpyArray gender;
    std::string expected;
  };
  std::vector<Variant> variants = {
      {"mocap_framerate", NpyArray::fromString("female", true), "female"},
      {"mocap_frame_rate", NpyArray::fromString("male", false), "male"},  // |S4, b'male'
      {"mocap_framerate", NpyArray::fromString("b'male'", true), "male"},
      {"mocap_frame_rate", NpyArray::fromString("neutral", false), "neutral"},
  };
  for (const Variant& v : variants)
    for (bool compressed : {false, true}) {
      NpzArchive a = base;
      a.erase("mocap_framerate");
      a[v.rateKey] = NpyArray::fromDoubles({120.0}, {});
      a["gender"] = v.gender;
      writeNpz(path, a, compressed);
      Motion m = loadAmass(path);
      EXPECT_EQ(m.fps, 120.0) << v.rateKey;
      EXPECT_EQ(m.gender, v.expected);
      EXPECT_EQ(m.numFrames(), 5);
      EXPECT_EQ(m.dmpls.rows(), 5);
    }
  // No gender: neutral; frame rate stored as a 1-element int array.
  NpzArchive a = base;
  a.erase("gender");
  a["mocap_framerate"] = NpyArray::fromInt64({60}, {1}, DType::i4);
  writeNpz(path, a);
  Motion m = loadAmass(path);
  EXPECT_EQ(m.gender, "neutral");
  EXPECT_EQ(m.fps, 60.0);
  fs::remove_all(dir);
}

TEST(Amass, MapsSmplxPosesIntoSmplhLayout) {
  fs::path dir = tempDir();
  const int N = 3;
  NpzArchive a = amassArchive(N);
  std::vector<double> px(size_t(N) * 165);
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < 165; ++c) px[size_t(i * 165 + c)] = 1000.0 * i + c;  // value = column
  a["poses"] = NpyArray::fromDoubles(px, {N, 165});
  a.erase("mocap_framerate");
  a["mocap_frame_rate"] = NpyArray::fromDoubles({30.0}, {});
  a.erase("dmpls");
  std::string path = (dir / "x.npz").string();
  writeNpz(path, a, true);
  Motion m = loadAmass(path);
  ASSERT_EQ(m.poses.cols(), 156);
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < 22; ++j)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(m.poses(i, 3 * j + c), 1000.0 * i + 3 * j + c);
    for (int j = 22; j < 52; ++j)  // SMPL-X hands start at joint 25
      for (int c = 0; c < 3; ++c) EXPECT_EQ(m.poses(i, 3 * j + c), 1000.0 * i + 3 * (j + 3) + c);
  }
  EXPECT_EQ(m.dmpls.size(), 0);
  fs::remove_all(dir);
}

TEST(Amass, CleanErrors) {
  fs::path dir = tempDir();
  std::string path = (dir / "bad.npz").string();
  const NpzArchive base = amassArchive(4);
  const test::NpzLoad load = [](const std::string& p) { loadAmass(p); };
  auto zeros = [](std::vector<int64_t> shape) { return test::zerosArray(shape); };
  const std::vector<test::BadEntry> bad = {
      {"poses", zeros({4, 72})},   {"poses", zeros({4, 156, 1})}, {"poses", zeros({0, 156})},
      {"trans", zeros({3, 3})},    {"trans", zeros({4, 2})},      {"betas", zeros({4, 16})},
      {"betas", zeros({0})},       {"dmpls", zeros({5, 8})},      {"mocap_framerate", zeros({})},
      {"mocap_framerate", zeros({2})},  {"gender", zeros({})},
      {"poses", NpyArray::fromString("poses")},
  };
  test::expectEntryErrors(base, path, load, {"poses", "trans", "betas", "mocap_framerate"}, bad);
  {
    std::vector<double> p(4 * 156, 0.0);
    p[17] = std::nan("");
    std::string msg = test::errorWithEntry(base, path, load, "poses", NpyArray::fromDoubles(p, {4, 156}));
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  }
  EXPECT_THROW(loadAmass((dir / "none.npz").string()), InputError);
  fs::remove_all(dir);
}

TEST(Amass, ResampleKeepsDurationAndMatchesDenserSampling) {
  Motion hi = analyticMotion(120, 2.0), lo = analyticMotion(30, 2.0);
  // Downsampling hits frames of the dense motion exactly.
  Motion down = resample(hi, 30);
  ASSERT_EQ(down.numFrames(), lo.numFrames());
  EXPECT_EQ(down.fps, 30.0);
  EXPECT_LT((down.poses - lo.poses).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((down.trans - lo.trans).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((down.dmpls - lo.dmpls).cwiseAbs().maxCoeff(), 1e-9);
  // Upsampling reproduces the dense motion up to the interpolation error.
  Motion up = resample(lo, 120);
  ASSERT_EQ(up.numFrames(), hi.numFrames());
  double worst = 0;
  for (int i = 0; i < hi.numFrames(); ++i)
    for (int j = 0; j < 52; ++j)
      worst = std::max(worst, rotationDistance(up.poses.row(i).segment<3>(3 * j).transpose(),
                                               hi.poses.row(i).segment<3>(3 * j).transpose()));
  EXPECT_LT(worst, 5e-3);  // 0.3 degrees: slerp between frames 1/30 s apart
  EXPECT_GT(worst, 0.0);
  EXPECT_LT((up.trans - hi.trans).cwiseAbs().maxCoeff(), 1e-3);
  // Axis-angle values are interpolated continuously, not only as rotations.
  EXPECT_LT((up.poses - hi.poses).cwiseAbs().maxCoeff(), 1e-2);
  // Durations are kept for rates that do not divide evenly.
  for (double fps : {24.0, 25.0, 59.94, 7.0}) {
    Motion r = resample(hi, fps);
    double d0 = (hi.numFrames() - 1) / hi.fps, d1 = (r.numFrames() - 1) / r.fps;
    EXPECT_LE(std::abs(d0 - d1), 0.5 / fps + 1e-12) << fps;
    EXPECT_LT((r.poses.row(0) - hi.poses.row(0)).cwiseAbs().maxCoeff(), 1e-12);
  }
  Motion same = resample(hi, 120);
  EXPECT_LT((same.poses - hi.poses).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(resample(hi, 0), InputError);
  EXPECT_THROW(resample(hi, -5), InputError);
  EXPECT_THROW(resample(hi, std::nan("")), InputError);
}

TEST(Amass, ResampleSlerpsThroughPi) {
  // One joint turning about z from 3.0 to 3.3 rad: its axis-angle crosses the pi
  // boundary, where a naive conversion would flip sign.
  Motion m;
  m.skeleton = smplSkeleton();
  m.fps = 10;
  m.poses = RowMatrixXd::Zero(2, 72);
  m.trans = RowMatrixXd::Zero(2, 3);
  m.poses(0, 5) = 3.0;
  m.poses(1, 5) = 3.3;
  Motion r = resample(m, 40);
  ASSERT_EQ(r.numFrames(), 5);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(r.poses(i, 5), 3.0 + 0.075 * i, 1e-9) << i;
    EXPECT_NEAR(r.poses(i, 3), 0.0, 1e-9);
  }
}

TEST(Amass, ZeroRootRemovesAndRestoresGlobalMotion) {
  Motion m = analyticMotion(30, 1.0);
  GlobalMotion g;
  Motion z = zeroRoot(m, &g);
  EXPECT_EQ(z.poses.leftCols(3), RowMatrixXd::Zero(m.numFrames(), 3));
  EXPECT_EQ(z.trans, RowMatrixXd::Zero(m.numFrames(), 3));
  EXPECT_EQ(z.poses.rightCols(153), m.poses.rightCols(153));
  EXPECT_EQ(g.root_orient, RowMatrixXd(m.poses.leftCols(3)));
  EXPECT_EQ(g.trans, m.trans);
  Motion back = restoreGlobalMotion(z, g);
  EXPECT_EQ(back.poses, m.poses);
  EXPECT_EQ(back.trans, m.trans);
  GlobalMotion shortG{g.root_orient.topRows(3), g.trans.topRows(3)};
  EXPECT_THROW(restoreGlobalMotion(z, shortG), InputError);
}

// Rotating a motion to Y up rotates the posed body exactly when the body's root
// rest joint is given.
TEST(Amass, ZUpToYUpRotatesThePosedBody) {
  std::mt19937 g(5);
  std::uniform_real_distribution<double> u(-1, 1);
  BodyModel b;
  b.skeleton = smplSkeleton();
  const int V = 50, J = 24;
  b.v_template.resize(V, 3);
  for (int i = 0; i < 3 * V; ++i) b.v_template.data()[i] = u(g);
  b.shapedirs = RowMatrixXd::Zero(3 * V, 1);
  b.posedirs = RowMatrixXd::Zero(3 * V, 9 * (J - 1));
  b.J_regressor = RowMatrixXd::Zero(J, V);
  for (int j = 0; j < J; ++j) b.J_regressor(j, j) = 1;  // joint j sits at vertex j
  b.weights = RowMatrixXd::Zero(V, J);
  for (int v = 0; v < V; ++v) b.weights(v, v % J) = 1;
  b.faces.resize(1, 3);
  b.faces << 0, 1, 2;
  Motion m = analyticMotion(30, 0.3, false);
  m.poses = mapPoses(m.poses, smplhSkeleton(), smplSkeleton());
  m.skeleton = smplSkeleton();
  const Eigen::Vector3d root = restJoints(b, Eigen::VectorXd()).row(0).transpose();
  Motion y = zUpToYUp(m, root);
  const Eigen::Matrix3d Q = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((Q * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(), 1e-15);
  BodyPoser poser(b, Eigen::VectorXd());
  for (int i = 0; i < m.numFrames(); ++i) {
    BodyOutput o = poser.pose(m.poses.row(i), m.trans.row(i).transpose());
    BodyOutput r = poser.pose(y.poses.row(i), y.trans.row(i).transpose());
    RowMatrixXd expected = o.verts * Q.transpose();
    EXPECT_LT((r.verts - expected).cwiseAbs().maxCoeff(), 1e-12) << i;
  }
  Motion back = yUpToZUp(y, root);
  for (int i = 0; i < m.numFrames(); ++i)
    EXPECT_LT(rotationDistance(back.poses.row(i).head<3>().transpose(), m.poses.row(i).head<3>().transpose()), 1e-12);
  EXPECT_LT((back.trans - m.trans).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(back.poses.rightCols(69), m.poses.rightCols(69));
}
