// Evaluation metrics and result tables: identities of L2-V, L2-J, L2-N, jitter and
// drift, streaming against a plain batch computation, pooling, and the exact text of
// the tables.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "support/meshes.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/eval/metrics.hpp"
#include "trj/eval/tables.hpp"
#include "trj/geometry/operators.hpp"

using namespace trj;
using namespace trj::test;

namespace {

const double kPi = 3.14159265358979323846;

Vertices centredRows(const Vertices& X) { return X.rowwise() - X.colwise().mean(); }

/// A jittered icosphere with its vertex mean at the origin.
Mesh restSphere() {
  Mesh m = jitter(icosphere(2), 0.05, 7);
  m.V = centredRows(m.V);
  return m;
}

/// Open cylinder of radius 1 about the z axis: n segments around, m rings of quads.
/// Every face normal is perpendicular to z.
Mesh cylinder(int n, int m) {
  Mesh c;
  c.V.resize(n * (m + 1), 3);
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i < n; ++i)
      c.V.row(j * n + i) << std::cos(2 * kPi * i / n), std::sin(2 * kPi * i / n), double(j) / m;
  c.F.resize(2 * n * m, 3);
  int f = 0;
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      int a = j * n + i, b = j * n + (i + 1) % n, cc = a + n, d = b + n;
      c.F.row(f++) << a, b, d;
      c.F.row(f++) << a, d, cc;
    }
  return c;
}

/// A smooth motion: the rest shape blended towards deform() and translated.
Vertices smoothFrame(const Vertices& V, int t) {
  double w = 0.5 - 0.5 * std::cos(0.1 * t);
  Vertices X = (1 - w) * V + w * deform(V);
  X.rowwise() += Eigen::RowVector3d(0.01 * t, 0.002 * t * t, -0.3);
  return X;
}

MetricValues stream(const Mesh& rest, const std::vector<Vertices>& pred,
                    const std::vector<Vertices>& gt, int W, double toCm = 100) {
  SequenceMetrics m(rest, W, toCm);
  for (size_t t = 0; t < pred.size(); ++t) m.addFrame(pred[t], gt[t]);
  return m.result();
}

/// The definitions of docs/method.md section 6 written plainly over whole sequences.
MetricValues batch(const Mesh& rest, const std::vector<Vertices>& predIn,
                   const std::vector<Vertices>& gtIn, int W, double toCm) {
  const SparseMatrixd G = gradientOperator(rest.V, rest.F);
  const int T = int(predIn.size()), nv = rest.numVertices(), nf = rest.numFaces();
  std::vector<Vertices> P, Q;
  for (int t = 0; t < T; ++t) P.push_back(centredRows(predIn[size_t(t)]));
  for (int t = 0; t < T; ++t) Q.push_back(centredRows(gtIn[size_t(t)]));
  MetricValues r;
  r.frames = T;
  r.windowSize = W;
  double sv = 0, sj = 0, sn = 0;
  std::vector<double> frameErr(size_t(T), 0.0);
  for (int t = 0; t < T; ++t) {
    for (int v = 0; v < nv; ++v) frameErr[size_t(t)] += (P[size_t(t)].row(v) - Q[size_t(t)].row(v)).norm();
    sv += frameErr[size_t(t)];
    frameErr[size_t(t)] /= nv;
    FaceMatrices JP = jacobians(G, P[size_t(t)]), JQ = jacobians(G, Q[size_t(t)]);
    for (int f = 0; f < nf; ++f) sj += (JP.row(f) - JQ.row(f)).norm();
    auto NP = faceNormals(P[size_t(t)], rest.F), NQ = faceNormals(Q[size_t(t)], rest.F);
    for (int f = 0; f < nf; ++f) {
      if (NP.row(f).norm() == 0 || NQ.row(f).norm() == 0) {
        ++r.degenerateNormals;
        continue;
      }
      double c = std::max(-1.0, std::min(1.0, NP.row(f).dot(NQ.row(f))));
      sn += std::acos(c) * 180 / kPi;
      ++r.normalSamples;
    }
  }
  r.l2v_cm = toCm * sv / (double(T) * nv);
  r.l2j = sj / (double(T) * nf);
  r.l2n_deg = r.normalSamples ? sn / double(r.normalSamples) : 0;
  double jp = 0, jg = 0;
  for (int t = 1; t + 1 < T; ++t)
    for (int v = 0; v < nv; ++v) {
      jp += (P[size_t(t + 1)].row(v) - 2 * P[size_t(t)].row(v) + P[size_t(t - 1)].row(v)).norm();
      jg += (Q[size_t(t + 1)].row(v) - 2 * Q[size_t(t)].row(v) + Q[size_t(t - 1)].row(v)).norm();
    }
  r.jitterSamples = std::max(T - 2, 0);
  if (r.jitterSamples) {
    r.jitterPred_cm = toCm * jp / (double(r.jitterSamples) * nv);
    r.jitterGt_cm = toCm * jg / (double(r.jitterSamples) * nv);
    r.jitterRatio = r.jitterPred_cm / r.jitterGt_cm;
  }
  for (int k = 0; k * W < T; ++k) {
    double s = 0;
    long n = 0;
    for (int t = k * W; t < std::min(T, (k + 1) * W); ++t, ++n) s += frameErr[size_t(t)];
    r.drift_cm.push_back(toCm * s / double(n));
    r.driftFrames.push_back(n);
  }
  return r;
}

void expectNear(const MetricValues& a, const MetricValues& b, double tol) {
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.windowSize, b.windowSize);
  EXPECT_NEAR(a.l2v_cm, b.l2v_cm, tol * (1 + std::abs(b.l2v_cm)));
  EXPECT_NEAR(a.l2j, b.l2j, tol * (1 + std::abs(b.l2j)));
  EXPECT_NEAR(a.l2n_deg, b.l2n_deg, 1e-6);  // acos near 0 loses digits in the batch version
  EXPECT_EQ(a.normalSamples, b.normalSamples);
  EXPECT_EQ(a.degenerateNormals, b.degenerateNormals);
  EXPECT_NEAR(a.jitterPred_cm, b.jitterPred_cm, tol * (1 + std::abs(b.jitterPred_cm)));
  EXPECT_NEAR(a.jitterGt_cm, b.jitterGt_cm, tol * (1 + std::abs(b.jitterGt_cm)));
  EXPECT_EQ(a.jitterSamples, b.jitterSamples);
  ASSERT_EQ(a.jitterRatio.has_value(), b.jitterRatio.has_value());
  if (a.jitterRatio) EXPECT_NEAR(*a.jitterRatio, *b.jitterRatio, tol * (1 + *b.jitterRatio));
  ASSERT_EQ(a.drift_cm.size(), b.drift_cm.size());
  for (size_t k = 0; k < a.drift_cm.size(); ++k) {
    EXPECT_NEAR(a.drift_cm[k], b.drift_cm[k], tol * (1 + std::abs(b.drift_cm[k]))) << k;
    EXPECT_EQ(a.driftFrames[k], b.driftFrames[k]) << k;
  }
}

std::vector<Vertices> smoothSequence(const Vertices& V, int T) {
  std::vector<Vertices> s;
  for (int t = 0; t < T; ++t) s.push_back(smoothFrame(V, t));
  return s;
}

}  // namespace

TEST(SequenceMetrics, PerfectPredictionGivesZerosAndJitterRatioOne) {
  Mesh rest = restSphere();
  auto gt = smoothSequence(rest.V, 40);
  MetricValues r = stream(rest, gt, gt, 16);
  EXPECT_EQ(r.frames, 40);
  EXPECT_EQ(r.l2v_cm, 0.0);
  EXPECT_EQ(r.l2j, 0.0);
  EXPECT_EQ(r.l2n_deg, 0.0);
  EXPECT_EQ(r.normalSamples, 40 * rest.numFaces());
  EXPECT_EQ(r.degenerateNormals, 0);
  EXPECT_GT(r.jitterGt_cm, 0.0);
  EXPECT_EQ(r.jitterPred_cm, r.jitterGt_cm);
  ASSERT_TRUE(r.jitterRatio);
  EXPECT_EQ(*r.jitterRatio, 1.0);
  EXPECT_EQ(r.jitterSamples, 38);
  ASSERT_EQ(r.drift_cm.size(), 3u);
  for (double d : r.drift_cm) EXPECT_EQ(d, 0.0);
}

TEST(SequenceMetrics, StillSequenceHasJitterRatioOneAndNoneForShortOnes) {
  Mesh rest = restSphere();
  std::vector<Vertices> still(5, rest.V);
  MetricValues r = stream(rest, still, still, 32);
  EXPECT_EQ(r.jitterGt_cm, 0.0);
  ASSERT_TRUE(r.jitterRatio);
  EXPECT_EQ(*r.jitterRatio, 1.0);
  // The ground truth is still, the prediction is not: no finite ratio.
  std::vector<Vertices> moving = smoothSequence(rest.V, 5);
  MetricValues m = stream(rest, moving, still, 32);
  EXPECT_GT(m.jitterPred_cm, 0.0);
  EXPECT_FALSE(m.jitterRatio);
  // Two frames: no second difference.
  MetricValues two = stream(rest, {moving[0], moving[1]}, {still[0], still[1]}, 32);
  EXPECT_EQ(two.jitterSamples, 0);
  EXPECT_FALSE(two.jitterRatio);
  EXPECT_GT(two.l2v_cm, 0.0);
  // Nothing added yet.
  SequenceMetrics empty(rest, 32);
  MetricValues e = empty.result();
  EXPECT_EQ(e.frames, 0);
  EXPECT_EQ(e.l2v_cm, 0.0);
  EXPECT_TRUE(e.drift_cm.empty());
  EXPECT_FALSE(e.jitterRatio);
}

TEST(SequenceMetrics, RigidTranslationIsRemovedByCentring) {
  Mesh rest = restSphere();
  auto gt = smoothSequence(rest.V, 30);
  std::vector<Vertices> pred = gt;
  for (int t = 0; t < 30; ++t)  // accelerating: a second difference if it were not removed
    pred[size_t(t)].rowwise() += Eigen::RowVector3d(0.5 + 0.03 * t * t, -2.0, 0.1 * t);
  MetricValues r = stream(rest, pred, gt, 8);
  EXPECT_LT(r.l2v_cm, 1e-10);
  EXPECT_LT(r.l2j, 1e-10);
  EXPECT_LT(r.l2n_deg, 1e-6);
  ASSERT_TRUE(r.jitterRatio);
  EXPECT_NEAR(*r.jitterRatio, 1.0, 1e-8);
}

TEST(SequenceMetrics, UniformScaleHasKnownL2VAndL2J) {
  Mesh rest = restSphere();
  const double s = 1.3;
  std::vector<Vertices> gt(6, rest.V), pred(6, Vertices(s * rest.V));
  double meanNorm = rest.V.rowwise().norm().mean();
  MetricValues r = stream(rest, pred, gt, 4);
  EXPECT_NEAR(r.l2v_cm, (s - 1) * meanNorm * 100, 1e-10);
  // J = s P and J_gt = P with P = I - n n^T of rank 2: |(s - 1) P|_F = (s - 1) sqrt(2).
  EXPECT_NEAR(r.l2j, (s - 1) * std::sqrt(2.0), 1e-10);
  EXPECT_LT(r.l2n_deg, 1e-6);
  // Units: the same meshes in cm give the same L2-V with unitsToCm = 1.
  std::vector<Vertices> gtCm(6, Vertices(100 * rest.V)), predCm(6, Vertices(100 * s * rest.V));
  Mesh restCm{Vertices(100 * rest.V), rest.F};
  MetricValues c = stream(restCm, predCm, gtCm, 4, 1.0);
  EXPECT_NEAR(c.l2v_cm, r.l2v_cm, 1e-9);
  EXPECT_NEAR(c.l2j, r.l2j, 1e-10);
}

TEST(SequenceMetrics, RotationAboutTheAxisOfACylinderTurnsEveryNormalByTheAngle) {
  Mesh cyl = cylinder(24, 5);
  const double a = 0.4;  // radians
  Eigen::Matrix3d R = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Vertices rotated = cyl.V * R.transpose();
  MetricValues r = stream(cyl, {rotated, rotated}, {cyl.V, cyl.V}, 32);
  EXPECT_NEAR(r.l2n_deg, a * 180 / kPi, 1e-9);
  EXPECT_EQ(r.normalSamples, 2 * cyl.numFaces());
  // Every vertex is at radius 1 from the axis: |R x - x| = 2 sin(a/2).
  EXPECT_NEAR(r.l2v_cm, 200 * std::sin(a / 2), 1e-9);
  // (R - I) P: zero along the axis, length 2 sin(a/2) on the horizontal tangent.
  EXPECT_NEAR(r.l2j, 2 * std::sin(a / 2), 1e-9);

  // On a sphere the same rotation turns normals by at most a, and by a on average
  // only for faces whose normals are perpendicular to the axis.
  Mesh sphere = restSphere();
  MetricValues s = stream(sphere, {Vertices(sphere.V * R.transpose())}, {sphere.V}, 32);
  EXPECT_GT(s.l2n_deg, 0.3 * a * 180 / kPi);
  EXPECT_LT(s.l2n_deg, a * 180 / kPi);
}

TEST(SequenceMetrics, NoiseOnASmoothMotionHasTheExpectedJitter) {
  Mesh rest = restSphere();
  const int T = 200;
  const double sigma = 0.002;  // metres, per coordinate
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<Vertices> gt, pred;
  for (int t = 0; t < T; ++t) {
    Vertices X = rest.V * (1 + 0.05 * std::sin(0.05 * t));
    Vertices Y = X;
    for (Eigen::Index i = 0; i < Y.size(); ++i) Y.data()[i] += noise(rng);
    gt.push_back(X);
    pred.push_back(Y);
  }
  MetricValues r = stream(rest, pred, gt, 32);
  ASSERT_TRUE(r.jitterRatio);
  EXPECT_GT(*r.jitterRatio, 10.0);
  // e_{t+1} - 2 e_t + e_{t-1} has variance 6 sigma^2 per coordinate (less the 1/#V that
  // centring removes); the mean norm of a 3-d Gaussian of that variance is
  // sqrt(6 sigma^2) * 2 sqrt(2 / pi).
  const double nv = rest.numVertices();
  const double expected = 100 * std::sqrt(6 * sigma * sigma * (1 - 1 / nv)) * 2 * std::sqrt(2 / kPi);
  EXPECT_NEAR(r.jitterPred_cm, expected, 0.02 * expected);
  // The smooth part alone is far smaller.
  EXPECT_LT(r.jitterGt_cm, 0.05 * expected);
}

TEST(SequenceMetrics, DriftHasOneEntryPerWindowAndGrowsWithALinearError) {
  Mesh rest = restSphere();
  const int T = 70, W = 16;
  const double c = 0.01;
  std::vector<Vertices> gt(size_t(T), rest.V), pred;
  for (int t = 0; t < T; ++t) pred.push_back(rest.V * (1 + c * t));
  MetricValues r = stream(rest, pred, gt, W);
  ASSERT_EQ(r.drift_cm.size(), 5u);
  EXPECT_EQ(r.driftFrames, (std::vector<long>{16, 16, 16, 16, 6}));
  const double meanNorm = rest.V.rowwise().norm().mean();
  for (size_t k = 0; k < 5; ++k) {
    int first = int(k) * W, last = std::min(T, first + W) - 1;
    EXPECT_NEAR(r.drift_cm[k], 100 * c * meanNorm * 0.5 * (first + last), 1e-9) << k;
    if (k > 0) EXPECT_GT(r.drift_cm[k], r.drift_cm[k - 1]);
  }
  // The mean of the windows, weighted by their frames, is L2-V.
  double s = 0;
  for (size_t k = 0; k < 5; ++k) s += r.drift_cm[k] * double(r.driftFrames[k]);
  EXPECT_NEAR(s / T, r.l2v_cm, 1e-10);
}

TEST(SequenceMetrics, StreamingEqualsABatchComputation) {
  Mesh rest = restSphere();
  const int T = 37, W = 10;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Vertices> gt = smoothSequence(rest.V, T), pred;
  for (int t = 0; t < T; ++t) {
    Vertices Y = deform(gt[size_t(t)]) * 0.3 + gt[size_t(t)] * 0.7;
    for (Eigen::Index i = 0; i < Y.size(); ++i) Y.data()[i] += noise(rng);
    Y.rowwise() += Eigen::RowVector3d(0.1 * t, 0, 0);
    pred.push_back(Y);
  }
  // Collapse one face to a point in frame 5: it and its edge neighbours lose their normals.
  const int a = rest.F(0, 0), b = rest.F(0, 1), cc = rest.F(0, 2);
  pred[5].row(b) = pred[5].row(a);
  pred[5].row(cc) = pred[5].row(a);
  MetricValues s = stream(rest, pred, gt, W, 100);
  MetricValues ref = batch(rest, pred, gt, W, 100);
  EXPECT_GE(s.degenerateNormals, 4);
  EXPECT_GT(s.l2v_cm, 0.5);
  expectNear(s, ref, 1e-10);
}

TEST(SequenceMetrics, RejectsBadInput) {
  Mesh rest = restSphere();
  EXPECT_THROW(SequenceMetrics(rest, 0), InputError);
  EXPECT_THROW(SequenceMetrics(rest, 32, 0.0), InputError);
  EXPECT_THROW(SequenceMetrics(rest, 32, std::nan("")), InputError);
  Mesh bad = rest;
  bad.F(3, 1) = bad.F(3, 0);  // zero area
  EXPECT_THROW(SequenceMetrics(bad, 32), InputError);
  bad = rest;
  bad.F(2, 2) = rest.numVertices();
  EXPECT_THROW(SequenceMetrics(bad, 32), InputError);
  EXPECT_THROW(SequenceMetrics(Mesh{rest.V, Faces(0, 3)}, 32), InputError);

  SequenceMetrics m(rest, 32);
  Vertices shorter = rest.V.topRows(rest.numVertices() - 1);
  EXPECT_THROW(m.addFrame(shorter, rest.V), InputError);
  EXPECT_THROW(m.addFrame(rest.V, shorter), InputError);
  Vertices nan = rest.V;
  nan(4, 1) = std::nan("");
  EXPECT_THROW(m.addFrame(nan, rest.V), RuntimeFailure);
  EXPECT_THROW(m.addFrame(rest.V, nan), InputError);
  EXPECT_EQ(m.frames(), 0);
  m.addFrame(rest.V, rest.V);
  EXPECT_EQ(m.frames(), 1);
}

TEST(SequenceMetrics, CollapsedPredictionSkipsAndCountsItsNormals) {
  Mesh rest = restSphere();
  Vertices point = Vertices::Constant(rest.numVertices(), 3, 0.25);
  MetricValues r = stream(rest, {point, point, point}, {rest.V, rest.V, rest.V}, 32);
  EXPECT_EQ(r.normalSamples, 0);
  EXPECT_EQ(r.degenerateNormals, 3 * rest.numFaces());
  EXPECT_EQ(r.l2n_deg, 0.0);
  EXPECT_NEAR(r.l2v_cm, 100 * rest.V.rowwise().norm().mean(), 1e-10);
  // L2-N is shown as undefined, not as a perfect 0; both meshes are still: ratio 1.
  std::string md = categoryTableMarkdown({{"X", "walk", 1, 3, r}}, "walk");
  EXPECT_NE(md.find(" | - | 1.00 | 1 | 3 |"), std::string::npos) << md;
}

TEST(MetricsAggregator, WeightsByFramesAndPoolsDriftPerWindow) {
  MetricValues a, b;
  a.frames = 10, a.windowSize = 16, a.l2v_cm = 1.0, a.l2j = 0.1, a.l2n_deg = 2.0;
  a.normalSamples = 100, a.jitterPred_cm = 0.5, a.jitterGt_cm = 0.25, a.jitterSamples = 8;
  a.drift_cm = {1.0}, a.driftFrames = {10};
  b.frames = 30, b.windowSize = 16, b.l2v_cm = 3.0, b.l2j = 0.5, b.l2n_deg = 6.0;
  b.normalSamples = 300, b.degenerateNormals = 4, b.jitterPred_cm = 1.0, b.jitterGt_cm = 0.5;
  b.jitterSamples = 28, b.drift_cm = {2.0, 4.0}, b.driftFrames = {16, 14};
  MetricsAggregator agg;
  agg.add(a);
  agg.add(MetricValues{});  // no frames: ignored
  agg.add(b);
  EXPECT_EQ(agg.count(), 2);
  MetricValues r = agg.result();
  EXPECT_EQ(r.frames, 40);
  EXPECT_EQ(r.windowSize, 16);
  EXPECT_DOUBLE_EQ(r.l2v_cm, (10 * 1.0 + 30 * 3.0) / 40);
  EXPECT_DOUBLE_EQ(r.l2j, (10 * 0.1 + 30 * 0.5) / 40);
  EXPECT_DOUBLE_EQ(r.l2n_deg, (100 * 2.0 + 300 * 6.0) / 400);
  EXPECT_EQ(r.normalSamples, 400);
  EXPECT_EQ(r.degenerateNormals, 4);
  EXPECT_EQ(r.jitterSamples, 36);
  EXPECT_DOUBLE_EQ(r.jitterPred_cm, (8 * 0.5 + 28 * 1.0) / 36);
  EXPECT_DOUBLE_EQ(r.jitterGt_cm, (8 * 0.25 + 28 * 0.5) / 36);
  ASSERT_TRUE(r.jitterRatio);
  EXPECT_DOUBLE_EQ(*r.jitterRatio, r.jitterPred_cm / r.jitterGt_cm);
  ASSERT_EQ(r.drift_cm.size(), 2u);
  EXPECT_DOUBLE_EQ(r.drift_cm[0], (10 * 1.0 + 16 * 2.0) / 26);
  EXPECT_DOUBLE_EQ(r.drift_cm[1], 4.0);  // only b reaches window 1
  EXPECT_EQ(r.driftFrames, (std::vector<long>{26, 14}));

  MetricValues other = a;
  other.windowSize = 32;
  EXPECT_THROW(agg.add(other), InputError);
  EXPECT_EQ(MetricsAggregator().result().frames, 0);
}

TEST(MetricsAggregator, PoolsRealSequencesAssociatively) {
  // Two real sequences of whole windows: frame-weighted L2-V, drift averaged over the
  // sequences that reach a window, and pooling an aggregate equals pooling its parts.
  Mesh rest = restSphere();
  std::vector<Vertices> gt1 = smoothSequence(rest.V, 16), gt2 = smoothSequence(rest.V, 32), p1, p2;
  for (auto& X : gt1) p1.push_back(X * 1.1);
  for (auto& X : gt2) p2.push_back(X * 0.95);
  MetricValues r1 = stream(rest, p1, gt1, 8), r2 = stream(rest, p2, gt2, 8);
  MetricsAggregator agg;
  agg.add(r1);
  agg.add(r2);
  MetricValues r = agg.result();
  EXPECT_NEAR(r.l2v_cm, (16 * r1.l2v_cm + 32 * r2.l2v_cm) / 48, 1e-12);
  EXPECT_EQ(r.drift_cm.size(), 4u);
  EXPECT_NEAR(r.drift_cm[0], 0.5 * (r1.drift_cm[0] + r2.drift_cm[0]), 1e-12);
  EXPECT_NEAR(r.drift_cm[3], r2.drift_cm[3], 1e-12);
  MetricsAggregator outer, inner;
  inner.add(r2);
  outer.add(r1);
  outer.add(inner.result());
  expectNear(outer.result(), r, 1e-12);
}

namespace {

MetricValues values(long frames, double l2v, double l2j, double l2n, double jp, double jg,
                    std::vector<double> drift, std::vector<long> driftFrames) {
  MetricValues v;
  v.frames = frames;
  v.windowSize = 32;
  v.l2v_cm = l2v;
  v.l2j = l2j;
  v.l2n_deg = l2n;
  v.normalSamples = frames * 10;
  v.jitterPred_cm = jp;
  v.jitterGt_cm = jg;
  v.jitterSamples = frames - 2;
  v.jitterRatio = jp / jg;
  v.drift_cm = std::move(drift);
  v.driftFrames = std::move(driftFrames);
  return v;
}

std::vector<MethodResult> smallResults() {
  return {
      {"TRJ", "walk", 2, 100, values(100, 1.5, 0.25, 6.0, 0.2, 0.2, {1, 2, 3, 4}, {32, 32, 32, 4})},
      {"TRJ", "run", 1, 100, values(100, 2.5, 0.35, 8.0, 0.3, 0.2, {2, 2.5, 3, 3.5}, {32, 32, 32, 4})},
      {"NJF(M_t)", "walk", 2, 100, values(100, 6.85, 0.34, 8.12, 0.6, 0.2, {7, 6.5, 7, 6}, {32, 32, 32, 4})},
  };
}

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') fields.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else fields.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) rows.push_back(splitCsvLine(line));
  return rows;
}

}  // namespace

TEST(Tables, CategoryTableText) {
  EXPECT_EQ(categoryTableMarkdown(smallResults(), "walk"),
            "### walk\n\n"
            "| method | L2-V (cm) | L2-J | L2-N (deg) | jitter ratio | sequences | frames |\n"
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n"
            "| TRJ | 1.50 | 0.250 | 6.00 | 1.00 | 2 | 100 |\n"
            "| NJF(M_t) | 6.85 | 0.340 | 8.12 | 3.00 | 2 | 100 |\n");
  EXPECT_EQ(categoryTableMarkdown(smallResults(), "run"),
            "### run\n\n"
            "| method | L2-V (cm) | L2-J | L2-N (deg) | jitter ratio | sequences | frames |\n"
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n"
            "| TRJ | 2.50 | 0.350 | 8.00 | 1.50 | 1 | 100 |\n"
            "| NJF(M_t) | - | - | - | - | - | - |\n");
  // Pooled: TRJ jitter (0.2*98 + 0.3*98) / (0.2*98 + 0.2*98) = 1.25.
  EXPECT_EQ(categoryTableMarkdown(smallResults(), "all"),
            "### all\n\n"
            "| method | L2-V (cm) | L2-J | L2-N (deg) | jitter ratio | sequences | frames |\n"
            "| --- | ---: | ---: | ---: | ---: | ---: | ---: |\n"
            "| TRJ | 2.00 | 0.300 | 7.00 | 1.25 | 3 | 200 |\n"
            "| NJF(M_t) | 6.85 | 0.340 | 8.12 | 3.00 | 2 | 100 |\n");
}

TEST(Tables, CombinedTableText) {
  EXPECT_EQ(combinedTableMarkdown(smallResults()),
            "### all categories\n\n"
            "Each cell: L2-V (cm) / L2-J / L2-N (deg) / jitter ratio.\n\n"
            "| method | walk | run | all |\n"
            "| --- | --- | --- | --- |\n"
            "| TRJ | 1.50 / 0.250 / 6.00 / 1.00 | 2.50 / 0.350 / 8.00 / 1.50 | 2.00 / 0.300 / 7.00 / 1.25 |\n"
            "| NJF(M_t) | 6.85 / 0.340 / 8.12 / 3.00 | - / - / - / - | 6.85 / 0.340 / 8.12 / 3.00 |\n");
}

TEST(Tables, DriftTableText) {
  EXPECT_EQ(driftTableMarkdown(smallResults()),
            "### drift: all\n\n"
            "L2-V (cm) by window; window k holds frames [32k, 32(k+1)).\n\n"
            "| method | 0 | 1 | 2 | 3 |\n"
            "| --- | ---: | ---: | ---: | ---: |\n"
            "| TRJ | 1.50 | 2.25 | 3.00 | 3.75 |\n"
            "| NJF(M_t) | 7.00 | 6.50 | 7.00 | 6.00 |\n");
  auto r = smallResults();
  r[2].values.drift_cm.resize(2);
  r[2].values.driftFrames.resize(2);
  EXPECT_NE(driftTableMarkdown(r, "walk").find("| NJF(M_t) | 7.00 | 6.50 | - | - |\n"),
            std::string::npos);
}

TEST(Tables, ResultsMarkdownHoldsEveryTable) {
  auto r = smallResults();
  EXPECT_EQ(resultsMarkdown(r), categoryTableMarkdown(r, "walk") + "\n" +
                                    categoryTableMarkdown(r, "run") + "\n" +
                                    categoryTableMarkdown(r, "all") + "\n" +
                                    combinedTableMarkdown(r));
}

TEST(Tables, CsvParsesBack) {
  auto results = smallResults();
  results[2].method = "NJF(M_t), \"v2\"";  // needs quoting
  results[2].values.jitterRatio.reset();  // undefined: empty field
  auto rows = parseCsv(resultsCsv(results));
  ASSERT_EQ(rows.size(), 6u);  // header, TRJ walk/run/all, NJF walk/all
  EXPECT_EQ(rows[0], (std::vector<std::string>{"method", "category", "sequences", "frames", "l2v_cm",
                                               "l2j", "l2n_deg", "jitter_ratio", "jitter_pred_cm",
                                               "jitter_gt_cm", "normal_samples",
                                               "degenerate_normals"}));
  for (auto& row : rows) ASSERT_EQ(row.size(), 12u);
  EXPECT_EQ(rows[1][0], "TRJ");
  EXPECT_EQ(rows[1][1], "walk");
  EXPECT_EQ(rows[2][1], "run");
  EXPECT_EQ(rows[3][1], "all");
  EXPECT_EQ(rows[4][0], "NJF(M_t), \"v2\"");
  EXPECT_EQ(rows[4][1], "walk");
  EXPECT_EQ(rows[5][1], "all");
  auto num = [](const std::string& s) { return std::stod(s); };
  EXPECT_EQ(rows[2][2], "1");
  EXPECT_EQ(rows[2][3], "100");
  EXPECT_DOUBLE_EQ(num(rows[2][4]), 2.5);
  EXPECT_DOUBLE_EQ(num(rows[2][5]), 0.35);
  EXPECT_DOUBLE_EQ(num(rows[2][6]), 8.0);
  EXPECT_DOUBLE_EQ(num(rows[2][7]), 1.5);
  EXPECT_DOUBLE_EQ(num(rows[2][8]), 0.3);
  EXPECT_DOUBLE_EQ(num(rows[2][9]), 0.2);
  EXPECT_EQ(rows[2][10], "1000");
  EXPECT_EQ(rows[2][11], "0");
  EXPECT_NEAR(num(rows[3][4]), 2.0, 1e-12);
  EXPECT_NEAR(num(rows[3][7]), 1.25, 1e-9);
  EXPECT_EQ(rows[3][2], "3");
  EXPECT_EQ(rows[3][3], "200");
  EXPECT_EQ(rows[4][7], "");
  EXPECT_DOUBLE_EQ(num(rows[4][8]), 0.6);

  auto drift = parseCsv(driftCsv(smallResults()));
  ASSERT_EQ(drift.size(), 1u + 5 * 4);
  EXPECT_EQ(drift[0], (std::vector<std::string>{"method", "category", "window", "first_frame",
                                                "frames", "l2v_cm"}));
  EXPECT_EQ(drift[12], (std::vector<std::string>{"TRJ", "all", "3", "96", "8", "3.75"}));
  EXPECT_EQ(drift[20], (std::vector<std::string>{"NJF(M_t)", "all", "3", "96", "4", "6"}));
}

TEST(Tables, RejectsAmbiguousResults) {
  auto r = smallResults();
  r.push_back(r[0]);
  EXPECT_THROW(resultsCsv(r), InputError);
  r = smallResults();
  r[1].category = "all";
  EXPECT_THROW(resultsMarkdown(r), InputError);
  r = smallResults();
  r[1].method = "";
  EXPECT_THROW(combinedTableMarkdown(r), InputError);
  r = smallResults();
  r[1].values.windowSize = 16;  // cannot pool TRJ's categories
  EXPECT_THROW(driftTableMarkdown(r), InputError);
}

TEST(Tables, WritesFourFilesAtomically) {
  auto dir = tempDir("metrics-tables");
  auto out = (dir / "eval" / "nested").string();
  auto results = smallResults();
  auto paths = writeResultTables(out, results);
  ASSERT_EQ(paths.size(), 4u);
  EXPECT_EQ(readFile(paths[0]), resultsMarkdown(results));
  EXPECT_EQ(readFile(paths[1]), resultsCsv(results));
  EXPECT_EQ(readFile(paths[2]), driftTableMarkdown(results, "walk") + "\n" +
                                     driftTableMarkdown(results, "run") + "\n" +
                                     driftTableMarkdown(results, "all"));
  EXPECT_EQ(readFile(paths[3]), driftCsv(results));
  for (auto& e : std::filesystem::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  // Bad results write nothing.
  auto bad = results;
  bad.push_back(bad[0]);
  auto out2 = (dir / "bad").string();
  EXPECT_THROW(writeResultTables(out2, bad), InputError);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(out2) / "metrics.md"));
  std::filesystem::remove_all(dir);
}
