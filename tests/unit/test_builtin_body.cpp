// The built-in body: a closed, oriented, genus-0 humanoid at every resolution and
// for betas of +-3; skinning weights, joint regressor, shape coefficients that do
// what they claim, determinism and the .npz round trip.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <unistd.h>

#include "trj/body/body_model.hpp"
#include "trj/body/builtin_body.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace trj {
namespace {

constexpr int kMaxGridTested = 6;  // 18288 faces; the issue asks for about 1k to 15k

/// Bodies are built once per grid and shared by the tests of this file. How long a
/// build takes is measured by benchmarks/bench_builtin_body.cpp.
const BuiltinBody& body(int grid) {
  static std::map<int, BuiltinBody> cache;
  auto it = cache.find(grid);
  if (it == cache.end()) {
    BuiltinBodyOptions o;
    o.targetFaces = builtinFaceCount(grid);
    it = cache.emplace(grid, makeBuiltinBody(o)).first;
  }
  return it->second;
}

Eigen::VectorXd unit(int i, double x) {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(kBuiltinShapeCount);
  b[i] = x;
  return b;
}

// ---- combinatorial checks, written here independently of the library ------------

/// Returns "" when F is a closed, consistently oriented 2-manifold with one
/// component, Euler characteristic 2, single-cycle vertex links, every vertex used
/// and no duplicate or index-degenerate faces; otherwise what is wrong.
std::string topologyProblem(const Faces& F, int V) {
  std::map<std::pair<int, int>, int> directed;  // (a, b) -> count
  std::set<std::array<int, 3>> sorted;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    std::array<int, 3> t{F(f, 0), F(f, 1), F(f, 2)};
    for (int v : t)
      if (v < 0 || v >= V) return "face index out of range";
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return "face with a repeated index";
    for (int k = 0; k < 3; ++k)
      if (++directed[{t[size_t(k)], t[size_t((k + 1) % 3)]}] > 1) return "directed edge used twice (orientation)";
    std::sort(t.begin(), t.end());
    if (!sorted.insert(t).second) return "duplicate face";
  }
  for (const auto& [e, n] : directed)
    if (!directed.count({e.second, e.first})) return "edge with one face (boundary)";
  const long E = long(directed.size()) / 2;
  // Vertex links: for face (v, a, b) the link of v has the edge a -> b.
  std::vector<std::map<int, int>> link(static_cast<size_t>(V));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      int v = F(f, k), a = F(f, (k + 1) % 3), b = F(f, (k + 2) % 3);
      if (!link[size_t(v)].emplace(a, b).second) return "vertex link branches";
    }
  for (int v = 0; v < V; ++v) {
    const auto& L = link[size_t(v)];
    if (L.size() < 3) return "vertex " + std::to_string(v) + " has fewer than 3 faces";
    int start = L.begin()->first, cur = start;
    size_t steps = 0;
    do {
      auto it = L.find(cur);
      if (it == L.end()) return "vertex link is not closed";
      cur = it->second;
      ++steps;
    } while (cur != start && steps <= L.size());
    if (steps != L.size()) return "vertex link is not a single cycle";
  }
  if (V - E + long(F.rows()) != 2) return "Euler characteristic " + std::to_string(V - E + long(F.rows()));
  // One component (union-find over face edges).
  std::vector<int> parent(static_cast<size_t>(V));
  for (int v = 0; v < V; ++v) parent[size_t(v)] = v;
  std::function<int(int)> find = [&](int x) { return parent[size_t(x)] == x ? x : parent[size_t(x)] = find(parent[size_t(x)]); };
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) parent[size_t(find(F(f, k)))] = find(F(f, (k + 1) % 3));
  for (int v = 0; v < V; ++v)
    if (find(v) != find(0)) return "more than one component";
  return "";
}

Eigen::Vector3d faceNormal(const Vertices& V, const Faces& F, Eigen::Index f) {
  Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  return (b - a).cross(c - a);  // length = 2 area
}

double signedVolume(const Vertices& V, const Faces& F) {
  double s = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    s += Eigen::Vector3d(V.row(F(f, 0))).dot(Eigen::Vector3d(V.row(F(f, 1))).cross(Eigen::Vector3d(V.row(F(f, 2)))));
  return s / 6;
}

/// Geometric checks of one shape against the template: positive volume, no face
/// much smaller than the mean, no face turned over relative to the template.
void expectSoundGeometry(const Vertices& V, const Vertices& rest, const Faces& F, const std::string& what) {
  ASSERT_TRUE(V.allFinite()) << what;
  EXPECT_GT(signedVolume(V, F), 0.005) << what << ": signed volume";
  double mean = 0, minA = 1e300, minDot = 1e300;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d n = faceNormal(V, F, f), n0 = faceNormal(rest, F, f);
    mean += n.norm() / 2;
    minA = std::min(minA, n.norm() / 2);
    minDot = std::min(minDot, n.normalized().dot(n0.normalized()));
  }
  mean /= double(F.rows());
  EXPECT_GT(minA, 1e-3 * mean) << what << ": degenerate face";
  EXPECT_GT(minDot, 0.0) << what << ": a face is turned over";
}

/// Generalised winding number of point p (1 inside a closed outward mesh, 0 outside).
double windingNumber(const Vertices& V, const Faces& F, const Eigen::Vector3d& p) {
  double w = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d a = Eigen::Vector3d(V.row(F(f, 0))) - p, b = Eigen::Vector3d(V.row(F(f, 1))) - p,
                    c = Eigen::Vector3d(V.row(F(f, 2))) - p;
    double la = a.norm(), lb = b.norm(), lc = c.norm();
    double num = a.dot(b.cross(c));
    double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    w += 2 * std::atan2(num, den);
  }
  return w / (4 * M_PI);
}

// ---- measurements for the shape coefficients -------------------------------------

/// Total length of the cross-section of the mesh with the plane coord[axis] = value,
/// counting only segments whose midpoint passes `keep`.
double sliceLength(const Vertices& V, const Faces& F, int axis, double value,
                   const std::function<bool(const Eigen::Vector3d&)>& keep) {
  double len = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    std::vector<Eigen::Vector3d> pts;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d a = V.row(F(f, k)), b = V.row(F(f, (k + 1) % 3));
      double da = a[axis] - value, db = b[axis] - value;
      if ((da < 0) != (db < 0)) pts.push_back(a + (b - a) * (da / (da - db)));
    }
    if (pts.size() == 2 && keep((pts[0] + pts[1]) / 2)) len += (pts[0] - pts[1]).norm();
  }
  return len;
}

RowMatrixXd joints(const BuiltinBody& b, const Vertices& V) { return b.model.J_regressor * V; }
double dist(const RowMatrixXd& J, int a, int c) { return (J.row(a) - J.row(c)).norm(); }

// ---- tests ------------------------------------------------------------------------

TEST(BuiltinBody, FaceCountsAndSnapping) {
  std::vector<int> counts = builtinFaceCounts();
  ASSERT_EQ(int(counts.size()), kBuiltinMaxGrid);
  for (int n = 1; n <= kBuiltinMaxGrid; ++n) {
    EXPECT_EQ(counts[size_t(n - 1)], builtinFaceCount(n));
    EXPECT_EQ(builtinGridForFaces(builtinFaceCount(n)), n);
    EXPECT_EQ(builtinFaceCount(n), builtinFaceCount(1) * n * n);
  }
  // The asked-for range, about 1k to 15k faces, is covered by grids 2..5 (6 above).
  EXPECT_LE(builtinFaceCount(2), 2500);
  EXPECT_GE(builtinFaceCount(5), 12000);
  EXPECT_EQ(builtinGridForFaces(8000), 4);
  EXPECT_EQ(builtinGridForFaces(1), 1);
  EXPECT_EQ(builtinGridForFaces(1000000), kBuiltinMaxGrid);
  EXPECT_THROW(builtinGridForFaces(0), InputError);
  for (int n = 1; n <= 3; ++n) {
    EXPECT_EQ(body(n).model.faces.rows(), builtinFaceCount(n));
    EXPECT_EQ(body(n).model.numVertices(), builtinFaceCount(n) / 2 + 2);  // genus 0
    EXPECT_EQ(body(n).grid, n);
  }
}

TEST(BuiltinBody, ClosedManifoldOrientedAtEveryResolutionAndBetasOfThree) {
  for (int n = 1; n <= kMaxGridTested; ++n) {
    const BuiltinBody& b = body(n);
    const Faces& F = b.model.faces;
    const Vertices& T = b.model.v_template;
    EXPECT_EQ(topologyProblem(F, b.model.numVertices()), "") << "grid " << n;
    expectSoundGeometry(T, T, F, "grid " + std::to_string(n) + " template");
    for (int i = 0; i < kBuiltinShapeCount; ++i)
      for (double x : {-3.0, 3.0})
        expectSoundGeometry(builtinShapedVertices(b, unit(i, x)), T, F,
                            "grid " + std::to_string(n) + " beta[" + std::to_string(i) + "] = " + std::to_string(x));
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      Eigen::VectorXd beta = sampleBuiltinBetas(seed, kBuiltinShapeCount, 2.0, 3.0);
      expectSoundGeometry(builtinShapedVertices(b, beta), T, F,
                          "grid " + std::to_string(n) + " random betas seed " + std::to_string(seed));
      // All coefficients at their extremes together.
      expectSoundGeometry(builtinShapedVertices(b, 3.0 * beta.array().sign().matrix()), T, F,
                          "grid " + std::to_string(n) + " corner betas seed " + std::to_string(seed));
    }
  }
}

TEST(BuiltinBody, TPoseLikeSmpl) {
  const BuiltinBody& b = body(4);
  const Vertices& T = b.model.v_template;
  // Feet on the floor and 1.70 m tall (exactly on the finest sampling; the grid
  // samples the same surface, so within a fraction of a millimetre here).
  EXPECT_NEAR(T.col(1).minCoeff(), 0.0, 2e-4);
  EXPECT_NEAR(T.col(1).maxCoeff(), 1.70, 2e-4);
  EXPECT_NEAR(T.col(0).maxCoeff(), -T.col(0).minCoeff(), 1e-9);  // left-right symmetric
  RowMatrixXd J = joints(b, T);
  const Skeleton& s = b.model.skeleton;
  ASSERT_EQ(b.model.numJoints(), 24);
  EXPECT_EQ(s.parents, smplSkeleton().parents);
  auto j = [&](const char* name) { return Eigen::Vector3d(J.row(s.find(name))); };
  EXPECT_NEAR(j("pelvis").y(), 0.93, 0.03);
  EXPECT_NEAR(j("head").y(), 1.52, 0.05);
  EXPECT_NEAR(j("left_knee").y(), 0.48, 0.04);
  EXPECT_NEAR(j("left_ankle").y(), 0.08, 0.02);
  EXPECT_GT(j("left_wrist").x(), 0.6);  // left is +X
  EXPECT_LT(j("right_wrist").x(), -0.6);
  EXPECT_NEAR(j("left_wrist").y(), j("left_shoulder").y(), 0.02);  // arms horizontal
  EXPECT_GT(j("left_foot").z(), j("left_ankle").z() + 0.08);       // facing +Z
  // Every joint inside the body, at zero and at the extremes of every coefficient.
  for (int jj = 0; jj < 24; ++jj)
    EXPECT_NEAR(windingNumber(T, b.model.faces, J.row(jj).transpose()), 1.0, 1e-6) << s.names[size_t(jj)];
  for (int i = 0; i < kBuiltinShapeCount; ++i)
    for (double x : {-3.0, 3.0}) {
      Vertices V = builtinShapedVertices(body(2), unit(i, x));
      RowMatrixXd Jb = joints(body(2), V);
      for (int jj = 0; jj < 24; ++jj)
        EXPECT_NEAR(windingNumber(V, body(2).model.faces, Jb.row(jj).transpose()), 1.0, 1e-6)
            << s.names[size_t(jj)] << " at beta[" << i << "] = " << x;
    }
}

TEST(BuiltinBody, SkinningWeights) {
  for (int n : {1, 4}) {
    const BodyModel& m = body(n).model;
    ASSERT_EQ(m.weights.rows(), m.numVertices());
    ASSERT_EQ(m.weights.cols(), 24);
    EXPECT_GE(m.weights.minCoeff(), 0.0);
    for (Eigen::Index v = 0; v < m.weights.rows(); ++v) {
      EXPECT_NEAR(m.weights.row(v).sum(), 1.0, 1e-12);
      EXPECT_LE((m.weights.row(v).array() > 0).count(), 4);
    }
    // Every joint moves part of the body.
    for (int j = 0; j < 24; ++j) EXPECT_GT(m.weights.col(j).maxCoeff(), 0.3) << m.skeleton.names[size_t(j)];
  }
  // Smooth: weights change little across an edge at the default resolution.
  const BodyModel& m = body(4).model;
  double worst = 0;
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, (m.weights.row(m.faces(f, k)) - m.weights.row(m.faces(f, (k + 1) % 3))).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 0.35);
  // Left and right are mirror images: the left hand's vertices are the right hand's mirrored.
  const int lw = m.skeleton.find("left_wrist"), rw = m.skeleton.find("right_wrist");
  EXPECT_NEAR(m.weights.col(lw).sum(), m.weights.col(rw).sum(), 1e-9);
}

TEST(BuiltinBody, JointRegressorReproducesAndFollowsTheSkeleton) {
  for (int n : {1, 2, 4}) {
    const BuiltinBody& b = body(n);
    const RowMatrixXd& R = b.model.J_regressor;
    ASSERT_EQ(R.rows(), 24);
    ASSERT_EQ(R.cols(), b.model.numVertices());
    EXPECT_GE(R.minCoeff(), 0.0) << "grid " << n;
    for (int j = 0; j < 24; ++j) {
      EXPECT_NEAR(R.row(j).sum(), 1.0, 1e-9);
      EXPECT_GE((R.row(j).array() > 0).count(), 6) << b.model.skeleton.names[size_t(j)];
    }
    RowMatrixXd J0 = builtinDesignJoints(Eigen::VectorXd());
    EXPECT_LT((R * b.model.v_template - J0).cwiseAbs().maxCoeff(), 1e-9) << "grid " << n;
  }
  // Shape changes move the regressed joints with the designed skeleton.
  const BuiltinBody& b = body(2);
  double worst = 0;
  for (int i = 0; i < kBuiltinShapeCount; ++i)
    for (double x : {-3.0, -1.0, 1.0, 3.0}) {
      RowMatrixXd J = joints(b, builtinShapedVertices(b, unit(i, x)));
      RowMatrixXd D = builtinDesignJoints(unit(i, x));
      double e = (J - D).rowwise().norm().maxCoeff();
      worst = std::max(worst, e);
      EXPECT_LT(e, std::abs(x) <= 1 ? 0.01 : 0.025) << "beta[" << i << "] = " << x;
    }
  std::cout << "[ measure  ] regressed vs designed joints, |beta_i| <= 3: max " << worst * 1000 << " mm\n";
}

TEST(BuiltinBody, ShapeCoefficientsDoWhatTheyClaim) {
  const BuiltinBody& b = body(3);
  const Faces& F = b.model.faces;
  const std::vector<BuiltinShapeInfo>& info = builtinShapes();
  ASSERT_EQ(int(info.size()), kBuiltinShapeCount);
  ASSERT_EQ(b.model.numShapes(), kBuiltinShapeCount);
  const RowMatrixXd J0 = joints(b, b.model.v_template);
  const Skeleton& s = b.model.skeleton;
  auto id = [&](const char* n) { return s.find(n); };
  const double yWaist = J0(id("spine1"), 1), yChest = J0(id("spine3"), 1) + 0.02;
  const double yHip = J0(id("left_hip"), 1) + 0.02, yThigh = 0.5 * (J0(id("left_hip"), 1) + J0(id("left_knee"), 1));
  const double xUpperArm = 0.5 * (J0(id("left_shoulder"), 0) + J0(id("left_elbow"), 0));
  auto band = [](const Vertices& V, double y, double h, int axis, bool max) {
    double r = max ? -1e9 : 1e9;
    for (Eigen::Index v = 0; v < V.rows(); ++v)
      if (std::abs(V(v, 1) - y) < h && std::abs(V(v, 0)) < 0.25) r = max ? std::max(r, V(v, axis)) : std::min(r, V(v, axis));
    return r;
  };
  using Measure = std::function<double(const Vertices&)>;
  std::map<std::string, Measure> measure = {
      {"height", [&](const Vertices& V) { return V.col(1).maxCoeff() - V.col(1).minCoeff(); }},
      {"girth", [&](const Vertices& V) { return sliceLength(V, F, 1, yWaist, [](const Eigen::Vector3d&) { return true; }); }},
      {"leg_length", [&](const Vertices& V) { return joints(b, V)(id("left_hip"), 1); }},
      {"torso_length", [&](const Vertices& V) { RowMatrixXd J = joints(b, V); return J(id("neck"), 1) - J(id("pelvis"), 1); }},
      {"arm_length", [&](const Vertices& V) { return dist(joints(b, V), id("left_shoulder"), id("left_wrist")); }},
      {"shoulder_width", [&](const Vertices& V) { return dist(joints(b, V), id("left_shoulder"), id("right_shoulder")); }},
      {"hip_width", [&](const Vertices& V) { return band(V, yHip, 0.03, 0, true) - band(V, yHip, 0.03, 0, false); }},
      {"belly", [&](const Vertices& V) { return band(V, yWaist, 0.03, 2, true); }},
      {"chest", [&](const Vertices& V) { return band(V, yChest, 0.03, 2, true); }},
      {"buttocks", [&](const Vertices& V) { return -band(V, yHip - 0.08, 0.04, 2, false); }},
      {"head_size", [&](const Vertices& V) { return V.col(1).maxCoeff() - joints(b, V)(id("head"), 1); }},
      {"neck_length", [&](const Vertices& V) { return dist(joints(b, V), id("neck"), id("head")); }},
      {"thigh_girth", [&](const Vertices& V) { return sliceLength(V, F, 1, yThigh, [](const Eigen::Vector3d& p) { return p.x() > 0; }); }},
      {"arm_girth", [&](const Vertices& V) { return sliceLength(V, F, 0, xUpperArm, [](const Eigen::Vector3d& p) { return p.y() > 1.0; }); }},
      {"foot_length", [&](const Vertices& V) {
         double lo = 1e9, hi = -1e9;
         for (Eigen::Index v = 0; v < V.rows(); ++v)
           if (V(v, 1) < 0.06 && V(v, 0) > 0) lo = std::min(lo, V(v, 2)), hi = std::max(hi, V(v, 2));
         return hi - lo;
       }},
      {"hand_size", [&](const Vertices& V) { return V.col(0).maxCoeff() - joints(b, V)(id("left_wrist"), 0); }},
  };
  ASSERT_EQ(measure.size(), info.size());
  for (int i = 0; i < kBuiltinShapeCount; ++i) {
    ASSERT_TRUE(measure.count(info[size_t(i)].name)) << info[size_t(i)].name;
    const Measure& m = measure[info[size_t(i)].name];
    std::vector<double> values;
    for (double x : {-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0}) values.push_back(m(builtinShapedVertices(b, unit(i, x))));
    for (size_t k = 1; k < values.size(); ++k)
      EXPECT_GT(values[k], values[k - 1]) << info[size_t(i)].name << " is not increasing at step " << k;
    // A one-sigma change is visible but plausible: between 0.2% and 12% of the measure
    // (offsets: at least 4 mm).
    double change = values[4] - values[3];
    EXPECT_GT(change, std::max(0.002 * std::abs(values[3]), 0.004 * (i >= 7 && i <= 9))) << info[size_t(i)].name;
    EXPECT_LT(change, 0.12 * std::abs(values[3]) + 0.03) << info[size_t(i)].name;
  }
  // Height: +1 is about +4% (+7 cm).
  double h0 = measure["height"](b.model.v_template), h1 = measure["height"](builtinShapedVertices(b, unit(0, 1)));
  EXPECT_NEAR(h1 / h0, 1.04, 0.002);
}

TEST(BuiltinBody, LinearModelIsTheDerivativeOfTheShapeFunction) {
  const BuiltinBody& b = body(2);
  EXPECT_EQ(builtinExactVertices(b, Eigen::VectorXd()), b.model.v_template);
  for (int i = 0; i < kBuiltinShapeCount; ++i) {
    // Central differences: the error of the linear model is second order.
    double e1 = (builtinExactVertices(b, unit(i, 0.1)) - builtinShapedVertices(b, unit(i, 0.1))).cwiseAbs().maxCoeff();
    double e2 = (builtinExactVertices(b, unit(i, 0.2)) - builtinShapedVertices(b, unit(i, 0.2))).cwiseAbs().maxCoeff();
    EXPECT_LT(e1, 1e-3) << i;
    if (e2 > 1e-9) EXPECT_NEAR(e2 / e1, 4.0, 0.5) << i;
    double e = (builtinExactVertices(b, unit(i, 1.0)) - builtinShapedVertices(b, unit(i, 1.0))).cwiseAbs().maxCoeff();
    EXPECT_LT(e, 0.005) << builtinShapes()[size_t(i)].name;
  }
}

TEST(BuiltinBody, DeterministicAndSeeded) {
  BuiltinBodyOptions o;
  o.targetFaces = builtinFaceCount(2);
  BuiltinBody a = makeBuiltinBody(o), c = makeBuiltinBody(o);
  EXPECT_EQ(a.model.v_template, c.model.v_template);
  EXPECT_EQ(a.model.faces, c.model.faces);
  EXPECT_EQ(a.model.shapedirs, c.model.shapedirs);
  EXPECT_EQ(a.model.weights, c.model.weights);
  EXPECT_EQ(a.model.J_regressor, c.model.J_regressor);
  EXPECT_EQ(a.softness, c.softness);
  EXPECT_EQ(a.model.v_template, body(2).model.v_template);

  EXPECT_EQ(sampleBuiltinBetas(7), sampleBuiltinBetas(7));
  EXPECT_NE(sampleBuiltinBetas(7), sampleBuiltinBetas(8));
  Eigen::VectorXd many = sampleBuiltinBetas(123, 20000);
  EXPECT_NEAR(many.mean(), 0.0, 0.03);
  EXPECT_NEAR(std::sqrt(many.squaredNorm() / many.size()), 1.0, 0.03);
  EXPECT_LE(sampleBuiltinBetas(5, 1000, 10.0, 3.0).cwiseAbs().maxCoeff(), 3.0);
  EXPECT_EQ(sampleBuiltinBetas(9, 5), sampleBuiltinBetas(9, 6).head(5));

  // Fewer shape components keep the first ones.
  o.numShapes = 10;
  BuiltinBody t = makeBuiltinBody(o);
  EXPECT_EQ(t.model.numShapes(), 10);
  EXPECT_EQ(t.model.shapedirs, a.model.shapedirs.leftCols(10));
}

TEST(BuiltinBody, SoftnessMap) {
  const BuiltinBody& b = body(3);
  const Vertices& T = b.model.v_template;
  ASSERT_EQ(b.softness.size(), b.model.numVertices());
  EXPECT_GE(b.softness.minCoeff(), 0.0);
  EXPECT_LE(b.softness.maxCoeff(), 1.0);
  const RowMatrixXd J = joints(b, T);
  const Skeleton& s = b.model.skeleton;
  double belly = 0, head = 0, hands = 0, feet = 0;
  for (Eigen::Index v = 0; v < T.rows(); ++v) {
    Eigen::Vector3d p = T.row(v);
    if (std::abs(p.y() - J(s.find("spine1"), 1)) < 0.04 && std::abs(p.x()) < 0.05 && p.z() > 0.05)
      belly = std::max(belly, b.softness[v]);
    if (p.y() > J(s.find("head"), 1) + 0.03) head = std::max(head, b.softness[v]);
    if (std::abs(p.x()) > std::abs(J(s.find("left_wrist"), 0)) + 0.02) hands = std::max(hands, b.softness[v]);
    if (p.y() < 0.05) feet = std::max(feet, b.softness[v]);
  }
  EXPECT_GT(belly, 0.8);
  EXPECT_LT(head, 0.01);
  EXPECT_LT(hands, 0.01);
  EXPECT_LT(feet, 0.01);
  Eigen::VectorXd w = softnessFromWeights(b.model);
  EXPECT_GE(w.minCoeff(), 0.0);
  EXPECT_LE(w.maxCoeff(), 1.0);
}

TEST(BuiltinBody, NpzRoundTripThroughTheUserPath) {
  const BuiltinBody& b = body(2);
  auto dir = std::filesystem::temp_directory_path() / ("trj-builtin-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "builtin.npz").string();
  saveBuiltinBody(b, path);
  BodyModel m = loadBodyModel(path);  // the same loader as a user's SMPL-H file
  EXPECT_EQ(m.v_template, b.model.v_template);
  EXPECT_EQ(m.faces, b.model.faces);
  EXPECT_EQ(m.shapedirs, b.model.shapedirs);
  EXPECT_EQ(m.weights, b.model.weights);
  EXPECT_EQ(m.J_regressor, b.model.J_regressor);
  EXPECT_EQ(m.posedirs.rows(), 3 * m.numVertices());
  EXPECT_EQ(m.posedirs.cols(), 9 * 23);
  EXPECT_EQ(m.skeleton.parents, smplSkeleton().parents);
  NpzArchive a = readNpz(path);
  ASSERT_TRUE(a.count("softness"));
  EXPECT_EQ(a.at("softness").shape, std::vector<int64_t>{int64_t(m.numVertices())});
  BuiltinBody l = loadBuiltinBody(path);
  EXPECT_EQ(l.softness, b.softness);
  // Posing the loaded model equals posing the built one.
  RowMatrixXd pose = RowMatrixXd::Zero(24, 3);
  pose(16, 2) = -1.0;
  pose(4, 0) = 0.8;
  Eigen::VectorXd betas = sampleBuiltinBetas(3, 16);
  EXPECT_LT((forward(m, betas, pose, Eigen::Vector3d(0.1, 0, 0)).verts -
             forward(b.model, betas, pose, Eigen::Vector3d(0.1, 0, 0)).verts).cwiseAbs().maxCoeff(), 1e-12);
  // A model file without 'softness' gets the weight-based map.
  saveBodyModel(b.model, (dir / "plain.npz").string());
  EXPECT_EQ(loadBuiltinBody((dir / "plain.npz").string()).softness, softnessFromWeights(b.model));
  std::filesystem::remove_all(dir);
}

TEST(BuiltinBody, BadInput) {
  BuiltinBodyOptions o;
  o.numShapes = 0;
  EXPECT_THROW(makeBuiltinBody(o), InputError);
  o.numShapes = 17;
  EXPECT_THROW(makeBuiltinBody(o), InputError);
  o = BuiltinBodyOptions{};
  o.targetFaces = -5;
  EXPECT_THROW(makeBuiltinBody(o), InputError);
  EXPECT_THROW(builtinShapedVertices(body(1), Eigen::VectorXd::Zero(17)), InputError);
  Eigen::VectorXd nan = Eigen::VectorXd::Zero(3);
  nan[1] = std::nan("");
  EXPECT_THROW(builtinShapedVertices(body(1), nan), InputError);
  EXPECT_THROW(builtinDesignJoints(nan), InputError);
  EXPECT_THROW(sampleBuiltinBetas(1, -1), InputError);
  Mesh m = builtinMesh(500, unit(0, 1.0));
  EXPECT_EQ(m.F.rows(), builtinFaceCount(1));
  EXPECT_EQ(m.V, builtinShapedVertices(body(1), unit(0, 1.0)));
}

}  // namespace
}  // namespace trj
