// Body models: loading/saving the SMPL .npz layout and the forward pass, checked
// against an independent plain-loop implementation of SMPL (Loper et al. 2015).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <unistd.h>

#include "support/body_models.hpp"
#include "support/npy.hpp"
#include "trj/body/body_model.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace fs = std::filesystem;
using namespace trj;
using trj::test::randomModel;

namespace {

fs::path tempDir() {
  fs::path d = fs::temp_directory_path() / ("trj_test_body_model_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

const std::vector<int> kTree5 = {-1, 0, 0, 1, 1};  // two branches below joint 0 and 1

// ---- independent reference: plain loops, 4x4 arrays, Rodrigues written out ----
struct M4 {
  double a[4][4];
};
M4 mul(const M4& x, const M4& y) {
  M4 r{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += x.a[i][k] * y.a[k][j];
      r.a[i][j] = s;
    }
  return r;
}
void rodrigues(const double w[3], double R[3][3]) {
  double th = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  double k[3] = {0, 0, 0};
  if (th > 0) for (int i = 0; i < 3; ++i) k[i] = w[i] / th;
  double K[3][3] = {{0, -k[2], k[1]}, {k[2], 0, -k[0]}, {-k[1], k[0], 0}};
  double KK[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      KK[i][j] = 0;
      for (int l = 0; l < 3; ++l) KK[i][j] += K[i][l] * K[l][j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      R[i][j] = (i == j ? 1.0 : 0.0) + std::sin(th) * K[i][j] + (1 - std::cos(th)) * KK[i][j];
}

Eigen::Matrix3d rod(const Eigen::RowVector3d& w) {
  double R[3][3], a[3] = {w[0], w[1], w[2]};
  rodrigues(a, R);
  Eigen::Matrix3d M;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) M(i, j) = R[i][j];
  return M;
}

struct RefOut {
  std::vector<double> verts;   // V*3
  std::vector<double> joints;  // J*3
};

RefOut referenceForward(const BodyModel& m, const std::vector<double>& betas, const std::vector<double>& pose,
                        const double trans[3], const std::vector<double>& dmpls) {
  const int V = m.numVertices(), J = m.numJoints(), S = m.numShapes(), P = 9 * (J - 1);
  const int D = int(m.dmpl_eigvec.cols());
  std::vector<double> vs(static_cast<size_t>(3 * V));
  for (int v = 0; v < V; ++v)
    for (int c = 0; c < 3; ++c) {
      double x = m.v_template(v, c);
      for (int s = 0; s < S && s < int(betas.size()); ++s) x += m.shapedirs(3 * v + c, s) * betas[size_t(s)];
      for (int d = 0; d < D && d < int(dmpls.size()); ++d) x += m.dmpl_eigvec(3 * v + c, d) * dmpls[size_t(d)];
      vs[size_t(3 * v + c)] = x;
    }
  std::vector<double> Jr(size_t(3 * J), 0.0);
  for (int j = 0; j < J; ++j)
    for (int v = 0; v < V; ++v)
      for (int c = 0; c < 3; ++c) Jr[size_t(3 * j + c)] += m.J_regressor(j, v) * vs[size_t(3 * v + c)];
  std::vector<double> feat(static_cast<size_t>(P));
  std::vector<M4> G(static_cast<size_t>(J));
  for (int j = 0; j < J; ++j) {
    double R[3][3];
    rodrigues(&pose[size_t(3 * j)], R);
    if (j > 0)
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) feat[size_t(9 * (j - 1) + 3 * r + c)] = R[r][c] - (r == c ? 1 : 0);
    M4 L{};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) L.a[r][c] = R[r][c];
      int p = m.skeleton.parents[size_t(j)];
      L.a[r][3] = Jr[size_t(3 * j + r)] - (p >= 0 ? Jr[size_t(3 * p + r)] : 0.0);
    }
    L.a[3][3] = 1;
    G[size_t(j)] = j == 0 ? L : mul(G[size_t(m.skeleton.parents[size_t(j)])], L);
  }
  RefOut out;
  out.verts.resize(size_t(3 * V));
  for (int v = 0; v < V; ++v) {
    double p[4] = {0, 0, 0, 1};
    for (int c = 0; c < 3; ++c) {
      p[c] = vs[size_t(3 * v + c)];
      for (int k = 0; k < P; ++k) p[c] += m.posedirs(3 * v + c, k) * feat[size_t(k)];
    }
    double q[3] = {0, 0, 0};
    for (int j = 0; j < J; ++j) {
      // A_j = G_j * [I, -J_j]
      M4 T{};
      for (int r = 0; r < 4; ++r) T.a[r][r] = 1;
      for (int r = 0; r < 3; ++r) T.a[r][3] = -Jr[size_t(3 * j + r)];
      M4 A = mul(G[size_t(j)], T);
      for (int r = 0; r < 3; ++r) {
        double s = 0;
        for (int c = 0; c < 4; ++c) s += A.a[r][c] * p[c];
        q[r] += m.weights(v, j) * s;
      }
    }
    for (int c = 0; c < 3; ++c) out.verts[size_t(3 * v + c)] = q[c] + trans[c];
  }
  out.joints.resize(size_t(3 * J));
  for (int j = 0; j < J; ++j)
    for (int c = 0; c < 3; ++c) out.joints[size_t(3 * j + c)] = G[size_t(j)].a[c][3] + trans[c];
  return out;
}

double maxDiff(const BodyOutput& o, const RefOut& r) {
  double e = 0;
  for (int i = 0; i < o.verts.size(); ++i) e = std::max(e, std::abs(o.verts.data()[i] - r.verts[size_t(i)]));
  for (int i = 0; i < o.joints.size(); ++i) e = std::max(e, std::abs(o.joints.data()[i] - r.joints[size_t(i)]));
  return e;
}

RowMatrixXd randomPose(int J, unsigned seed, double scale = 1.2) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-scale, scale);
  RowMatrixXd p(J, 3);
  for (int i = 0; i < 3 * J; ++i) p.data()[i] = u(g);
  return p;
}

std::vector<double> toStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
std::vector<double> toStd(const RowMatrixXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace

// ---- forward pass ------------------------------------------------------------

TEST(BodyModelForward, ZeroPoseZeroBetasGivesTemplate) {
  BodyModel m = randomModel(40, kTree5, 4, 0, 1);
  BodyOutput o = forward(m, Eigen::VectorXd::Zero(4), RowMatrixXd::Zero(5, 3), Eigen::Vector3d::Zero());
  EXPECT_LT((o.verts - m.v_template).cwiseAbs().maxCoeff(), 1e-12);
  RowMatrixXd J = m.J_regressor * m.v_template;
  EXPECT_LT((o.joints - J).cwiseAbs().maxCoeff(), 1e-12);
  for (int j = 0; j < 5; ++j) EXPECT_LT((o.transforms[size_t(j)].topLeftCorner<3, 3>() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
}

TEST(BodyModelForward, BetasAddShapeBlendShapes) {
  BodyModel m = randomModel(40, kTree5, 4, 0, 2);
  Eigen::VectorXd b(4);
  b << 0.7, -1.3, 2.0, 0.4;
  BodyOutput o = forward(m, b, RowMatrixXd::Zero(5, 3), Eigen::Vector3d::Zero());
  Eigen::VectorXd flat = m.shapedirs * b;
  Vertices expected = m.v_template + Eigen::Map<const Vertices>(flat.data(), 40, 3);
  EXPECT_LT((o.verts - expected).cwiseAbs().maxCoeff(), 1e-12);
  // Joints follow the regressor applied to the shaped template.
  EXPECT_LT((o.joints - m.J_regressor * expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((restJoints(m, b) - m.J_regressor * expected).cwiseAbs().maxCoeff(), 1e-12);

  // Fewer betas are zero-padded, extra ones ignored.
  Eigen::VectorXd shortB = b.head(2), longB(7);
  longB << b, 5, 6, 7;
  Eigen::VectorXd padded = Eigen::VectorXd::Zero(4);
  padded.head(2) = b.head(2);
  BodyOutput s1 = forward(m, shortB, RowMatrixXd::Zero(5, 3), Eigen::Vector3d::Zero());
  BodyOutput s2 = forward(m, padded, RowMatrixXd::Zero(5, 3), Eigen::Vector3d::Zero());
  EXPECT_LT((s1.verts - s2.verts).cwiseAbs().maxCoeff(), 1e-14);
  BodyOutput l = forward(m, longB, RowMatrixXd::Zero(5, 3), Eigen::Vector3d::Zero());
  EXPECT_LT((l.verts - o.verts).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(BodyModelForward, MatchesIndependentReference) {
  for (unsigned seed = 10; seed < 15; ++seed) {
    BodyModel m = randomModel(40, kTree5, 6, 3, seed);
    std::mt19937 g(seed);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    Eigen::VectorXd b(6), d(3);
    for (int i = 0; i < 6; ++i) b[i] = u(g);
    for (int i = 0; i < 3; ++i) d[i] = u(g);
    RowMatrixXd pose = randomPose(5, seed + 100, 1.5);
    Eigen::Vector3d t(u(g), u(g), u(g));
    BodyOutput o = forward(m, b, pose, t, d);
    RefOut r = referenceForward(m, toStd(b), toStd(pose), t.data(), toStd(d));
    EXPECT_LT(maxDiff(o, r), 1e-6) << "seed " << seed;
    EXPECT_LT(maxDiff(o, r), 1e-12) << "seed " << seed;  // it is in fact exact to round-off
    // transforms: rotation = product of the local rotations along the chain.
    for (int j = 0; j < 5; ++j)
      EXPECT_LT((o.transforms[size_t(j)].topRightCorner<3, 1>() - o.joints.row(j).transpose()).norm(), 1e-14);
    Eigen::Matrix3d R3 = rod(pose.row(0)) * rod(pose.row(1)) * rod(pose.row(3));
    EXPECT_LT((o.transforms[3].topLeftCorner<3, 3>() - R3).norm(), 1e-12);
  }
}

TEST(BodyModelForward, ZeroPosedirsAndSingleJoint) {
  BodyModel m = randomModel(30, kTree5, 2, 0, 21, 0, /*zeroPosedirs=*/true);
  RowMatrixXd pose = randomPose(5, 5);
  double t[3] = {0.1, 0.2, 0.3};
  BodyOutput o = forward(m, Eigen::VectorXd::Ones(2), pose, Eigen::Vector3d(t[0], t[1], t[2]));
  EXPECT_LT(maxDiff(o, referenceForward(m, {1, 1}, toStd(pose), t, {})), 1e-12);

  BodyModel one = randomModel(12, {-1}, 1, 0, 22);
  RowMatrixXd p1 = randomPose(1, 6);
  BodyOutput o1 = forward(one, Eigen::VectorXd(), p1, Eigen::Vector3d(t[0], t[1], t[2]));
  EXPECT_LT(maxDiff(o1, referenceForward(one, {}, toStd(p1), t, {})), 1e-12);
}

TEST(BodyModelForward, SequenceMatchesFramesAcrossBlocks) {
  BodyModel m = randomModel(25, kTree5, 3, 2, 31);
  const int N = 70;  // more than two blocks of 32
  RowMatrixXd poses(N, 15), trans(N, 3), dmpls(N, 2);
  std::mt19937 g(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < poses.size(); ++i) poses.data()[i] = u(g);
  for (int i = 0; i < trans.size(); ++i) trans.data()[i] = u(g);
  for (int i = 0; i < dmpls.size(); ++i) dmpls.data()[i] = u(g);
  Eigen::VectorXd b = Eigen::VectorXd::Constant(3, 0.5);
  BodyPoser poser(m, b);
  std::vector<Vertices> seq = poser.poseSequence(poses, trans, dmpls);
  ASSERT_EQ(int(seq.size()), N);
  for (int f : {0, 31, 32, 33, 69}) {
    BodyOutput o = poser.pose(poses.row(f), trans.row(f).transpose(), dmpls.row(f).transpose());
    EXPECT_LT((o.verts - seq[size_t(f)]).cwiseAbs().maxCoeff(), 1e-12) << f;
    double t[3] = {trans(f, 0), trans(f, 1), trans(f, 2)};
    RefOut r = referenceForward(m, toStd(b), toStd(RowMatrixXd(poses.row(f))), t, toStd(RowMatrixXd(dmpls.row(f))));
    EXPECT_LT(maxDiff(o, r), 1e-12) << f;
  }
  int calls = 0;
  poser.poseSequence(poses, trans, RowMatrixXd(), [&](int f, const BodyOutput& o) {
    EXPECT_EQ(f, calls++);
    EXPECT_EQ(o.verts.rows(), 25);
  });
  EXPECT_EQ(calls, N);
}

TEST(BodyModelForward, RejectsBadInput) {
  BodyModel m = randomModel(20, kTree5, 2, 0, 41);
  BodyPoser poser(m, Eigen::VectorXd());
  EXPECT_THROW(poser.pose(RowMatrixXd::Zero(4, 3), Eigen::Vector3d::Zero()), InputError);
  RowMatrixXd bad = RowMatrixXd::Zero(5, 3);
  bad(2, 1) = std::nan("");
  EXPECT_THROW(poser.pose(bad, Eigen::Vector3d::Zero()), InputError);
  EXPECT_THROW(poser.poseSequence(RowMatrixXd::Zero(3, 15), RowMatrixXd::Zero(2, 3)), InputError);
  Eigen::VectorXd nanBetas = Eigen::VectorXd::Constant(2, std::nan(""));
  EXPECT_THROW(BodyPoser(m, nanBetas), InputError);
}

// An SMPL-H-sized model (6890 vertices, 52 joints, 459 pose blend components, 4
// sparse skinning weights per vertex): the blocked sequence path gives every frame
// exactly as a single pose() does. Its speed is benchmarks/bench_body_model.cpp's.
TEST(BodyModelForward, SmplSizedSequenceMatchesSinglePoses) {
  std::vector<int> parents = {-1};
  for (int j = 1; j < 52; ++j) parents.push_back((j - 1) / 2);
  BodyModel m = randomModel(6890, parents, 16, 8, 51, 4);
  const int N = 40;
  RowMatrixXd poses(N, 156), trans = RowMatrixXd::Zero(N, 3);
  std::mt19937 g(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int i = 0; i < poses.size(); ++i) poses.data()[i] = u(g);
  BodyPoser poser(m, Eigen::VectorXd::Constant(16, 0.3));
  const std::vector<int> checked = {0, 17, 32, N - 1};  // both blocks of 32 frames
  std::vector<Vertices> frames;
  poser.poseSequence(poses, trans, RowMatrixXd(), [&](int f, const BodyOutput& o) {
    if (std::count(checked.begin(), checked.end(), f)) frames.push_back(o.verts);
  });
  ASSERT_EQ(frames.size(), checked.size());
  for (size_t k = 0; k < checked.size(); ++k) {
    BodyOutput o = poser.pose(poses.row(checked[k]), Eigen::Vector3d::Zero());
    EXPECT_LT((o.verts - frames[k]).cwiseAbs().maxCoeff(), 1e-12) << "frame " << checked[k];
  }
}

// ---- files -----------------------------------------------------------------

TEST(BodyModelFile, RoundTripAllDtypes) {
  fs::path dir = tempDir();
  BodyModel m = randomModel(40, kTree5, 4, 3, 61);
  m.gender = "female";
  for (bool f32 : {false, true})
    for (DType idx : {DType::i4, DType::i8, DType::u4})
      for (bool compress : {false, true}) {
        BodyModelFileOptions opt;
        opt.float32 = f32;
        opt.index_dtype = idx;
        opt.compress = compress;
        std::string path = (dir / "model.npz").string();
        saveBodyModel(m, path, opt);
        if (idx == DType::u4) {
          const NpzArchive written = readNpz(path);
          const NpyArray& k = written.at("kintree_table");
          EXPECT_EQ(k.dtype, DType::u4);
          EXPECT_EQ(k.toInt64()[0], 4294967295LL);
        }
        BodyModel r = loadBodyModel(path);
        const double tol = f32 ? 1e-6 : 0.0;
        EXPECT_EQ(r.skeleton.parents, m.skeleton.parents);
        EXPECT_EQ(r.skeleton.names[3], "joint3");
        EXPECT_EQ(r.faces, m.faces);
        EXPECT_LE((r.v_template - m.v_template).cwiseAbs().maxCoeff(), tol);
        EXPECT_LE((r.shapedirs - m.shapedirs).cwiseAbs().maxCoeff(), tol);
        EXPECT_LE((r.posedirs - m.posedirs).cwiseAbs().maxCoeff(), tol);
        EXPECT_LE((r.J_regressor - m.J_regressor).cwiseAbs().maxCoeff(), tol);
        EXPECT_LE((r.weights - m.weights).cwiseAbs().maxCoeff(), tol);
        EXPECT_LE((r.dmpl_eigvec - m.dmpl_eigvec).cwiseAbs().maxCoeff(), tol);
        EXPECT_EQ(r.gender, "female");
      }
  fs::remove_all(dir);
}

// Files written by other tools: int64 kintree with 4294967295 as the root's parent
// (SMPL-H as AMASS ships it), float32 arrays, extra entries, no gender.
TEST(BodyModelFile, ReadsForeignLayout) {
  fs::path dir = tempDir();
  std::string path = (dir / "foreign.npz").string();
  BodyModel m = randomModel(30, kTree5, 3, 0, 71);
  NpzArchive a;
  auto f32 = [](const RowMatrixXd& x, std::vector<int64_t> shape) {
    return NpyArray::fromDoubles(std::vector<double>(x.data(), x.data() + x.size()), shape, DType::f4);
  };
  a["v_template"] = f32(m.v_template, {30, 3});
  std::vector<int64_t> f(m.faces.data(), m.faces.data() + m.faces.size());
  a["f"] = NpyArray::fromInt64(f, {28, 3}, DType::u4);
  a["shapedirs"] = f32(m.shapedirs, {30, 3, 3});
  a["posedirs"] = f32(m.posedirs, {30, 3, 36});
  a["J_regressor"] = f32(m.J_regressor, {5, 30});
  a["weights"] = f32(m.weights, {30, 5});
  a["kintree_table"] = NpyArray::fromInt64({4294967295LL, 0, 0, 1, 1, 0, 1, 2, 3, 4}, {2, 5}, DType::i8);
  a["J"] = f32(m.J_regressor * m.v_template, {5, 3});
  a["bs_style"] = NpyArray::fromString("lbs");
  writeNpz(path, a, true);
  BodyModel r = loadBodyModel(path);
  EXPECT_EQ(r.skeleton.parents, kTree5);
  EXPECT_EQ(r.gender, "neutral");
  EXPECT_LT((r.posedirs - m.posedirs).cwiseAbs().maxCoeff(), 1e-6);

  // DMPL in a separate file.
  BodyModel withD = randomModel(30, kTree5, 3, 8, 72);
  saveDmpl(withD, (dir / "dmpl.npz").string());
  loadDmpl(r, (dir / "dmpl.npz").string());
  EXPECT_EQ(r.dmpl_eigvec, withD.dmpl_eigvec);
  BodyModel small = randomModel(20, kTree5, 3, 0, 73);
  std::string msg = test::inputErrorOf([&] { loadDmpl(small, (dir / "dmpl.npz").string()); });
  EXPECT_NE(msg.find("eigvec"), std::string::npos) << msg;
  fs::remove_all(dir);
}

TEST(BodyModelFile, JointNamesByCount) {
  fs::path dir = tempDir();
  std::vector<int> smpl = smplSkeleton().parents, smplh = smplhSkeleton().parents;
  BodyModel a = randomModel(30, smpl, 2, 0, 81);
  saveBodyModel(a, (dir / "a.npz").string());
  EXPECT_EQ(loadBodyModel((dir / "a.npz").string()).skeleton.names, smplSkeleton().names);
  BodyModel b = randomModel(60, smplh, 2, 0, 82);
  saveBodyModel(b, (dir / "b.npz").string());
  EXPECT_EQ(loadBodyModel((dir / "b.npz").string()).skeleton.names, smplhSkeleton().names);
  fs::remove_all(dir);
}

TEST(BodyModelFile, CleanErrorsForMissingAndMisShapedEntries) {
  fs::path dir = tempDir();
  std::string good = (dir / "good.npz").string(), bad = (dir / "bad.npz").string();
  BodyModel m = randomModel(20, kTree5, 2, 0, 91);
  saveBodyModel(m, good);
  const NpzArchive base = readNpz(good);
  const test::NpzLoad load = [](const std::string& p) { loadBodyModel(p); };
  auto zeros = [](std::vector<int64_t> shape) { return test::zerosArray(shape); };
  const std::vector<test::BadEntry> badEntries = {
      {"posedirs", zeros({20, 3, 35})},       // 9 (J - 1) = 36
      {"posedirs", zeros({20, 3})},
      {"shapedirs", zeros({19, 3, 2})},
      {"J_regressor", zeros({5, 19})},
      {"J_regressor", zeros({4, 20})},
      {"weights", zeros({20, 4})},
      {"v_template", zeros({20, 2})},
      {"f", NpyArray::fromInt64({0, 1, 20}, {1, 3})},   // index out of range
      {"f", NpyArray::fromInt64({0, 1, -1}, {1, 3})},
      {"kintree_table", NpyArray::fromInt64({-1, 0, 3, 1, 1, 0, 1, 2, 3, 4}, {2, 5})},  // parent after child
      {"kintree_table", NpyArray::fromInt64({7, 0, 0, 1, 1, 0, 1, 2, 3, 4}, {2, 5})},   // bad root
      {"kintree_table", NpyArray::fromInt64({-1, 0, 0, 1, 1}, {5})},
      {"weights", NpyArray::fromString("not numbers")},
  };
  test::expectEntryErrors(base, bad, load,
                          {"v_template", "f", "shapedirs", "posedirs", "J_regressor", "weights", "kintree_table"}, badEntries);
  // A non-finite value.
  NpyArray vt = NpyArray::fromMatrix(m.v_template);
  {
    std::vector<double> v = vt.toDoubles();
    v[7] = std::numeric_limits<double>::infinity();
    std::string msg = test::errorWithEntry(base, bad, load, "v_template", NpyArray::fromDoubles(v, {20, 3}));
    EXPECT_NE(msg.find("non-finite"), std::string::npos) << msg;
  }
  EXPECT_THROW(loadBodyModel((dir / "missing.npz").string()), InputError);
  fs::remove_all(dir);
}

// ---- pose mapping ------------------------------------------------------------

TEST(BodyModelPoses, MapsBetweenSmplAndSmplh) {
  RowMatrixXd h(3, 156);
  for (int i = 0; i < h.size(); ++i) h.data()[i] = 0.001 * i + 0.1;
  RowMatrixXd s = mapPoses(h, smplhSkeleton(), smplSkeleton());
  ASSERT_EQ(s.cols(), 72);
  EXPECT_EQ(s.leftCols(66), h.leftCols(66));
  EXPECT_EQ(s.rightCols(6), RowMatrixXd::Zero(3, 6));  // SMPL's hands
  RowMatrixXd back = mapPoses(s, smplSkeleton(), smplhSkeleton());
  ASSERT_EQ(back.cols(), 156);
  EXPECT_EQ(back.leftCols(66), h.leftCols(66));
  EXPECT_EQ(back.rightCols(90), RowMatrixXd::Zero(3, 90));  // fingers
  EXPECT_EQ(mapPoses(h, smplhSkeleton(), smplhSkeleton()), h);
  Skeleton other;
  for (int j = 0; j < 31; ++j) {
    other.parents.push_back(j - 1);
    other.names.push_back("j" + std::to_string(j));
  }
  EXPECT_THROW(mapPoses(RowMatrixXd::Zero(2, 93), other, smplSkeleton()), InputError);
  EXPECT_THROW(mapPoses(RowMatrixXd::Zero(2, 70), smplSkeleton(), smplSkeleton()), InputError);

  Motion m;
  m.skeleton = smplhSkeleton();
  m.poses = h;
  BodyModel smpl = randomModel(30, smplSkeleton().parents, 1, 0, 99);
  EXPECT_EQ(posesForModel(m, smpl), s);
}
