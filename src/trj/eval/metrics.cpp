#include "trj/eval/metrics.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "trj/core/error.hpp"
#include "trj/geometry/mesh_info.hpp"
#include "trj/geometry/operators.hpp"

namespace trj {

namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

Vertices centred(const Vertices& X) { return X.rowwise() - X.colwise().mean(); }

std::string rowsText(const Vertices& X) { return std::to_string(X.rows()); }

}  // namespace

SequenceMetrics::SequenceMetrics(const Mesh& rest, int windowSize, double unitsToCm)
    : F_(rest.F), toCm_(unitsToCm) {
  sums_.window = windowSize;
  const std::string where = "evaluation rest mesh";
  if (windowSize < 1)
    throw InputError("evaluation", "window size must be at least 1 (got " +
                                       std::to_string(windowSize) + ")");
  if (!std::isfinite(unitsToCm) || unitsToCm <= 0)
    throw InputError("evaluation", "the factor from mesh units to cm must be finite and positive");
  if (rest.numFaces() == 0) throw InputError(where, "the mesh has no faces");
  if (!rest.V.allFinite()) throw InputError(where, "a vertex coordinate is not finite");
  for (int f = 0; f < rest.numFaces(); ++f)
    for (int k = 0; k < 3; ++k)
      if (rest.F(f, k) < 0 || rest.F(f, k) >= rest.numVertices())
        throw InputError(where, "face " + std::to_string(f) + " has vertex index " +
                                    std::to_string(rest.F(f, k)) + " out of range (the mesh has " +
                                    std::to_string(rest.numVertices()) + " vertices)");
  const Eigen::VectorXd A = faceAreas(rest.V, rest.F);
  const double minArea = degenerateAreaThreshold(rest);
  for (int f = 0; f < rest.numFaces(); ++f)
    if (!(A[f] > minArea))
      throw InputError(where, "face " + std::to_string(f) +
                                  " has zero area, so its Jacobian is undefined (repair the mesh)");
  G_ = gradientOperator(rest.V, rest.F);
}

void SequenceMetrics::addFrame(const Vertices& predicted, const Vertices& groundTruth) {
  const Eigen::Index nv = G_.cols();
  const std::string where = "evaluation frame " + std::to_string(sums_.frames);
  if (predicted.rows() != nv || groundTruth.rows() != nv)
    throw InputError(where, "the prediction has " + rowsText(predicted) +
                                " vertices and the ground truth " + rowsText(groundTruth) +
                                ", the rest mesh " + std::to_string(nv));
  if (!groundTruth.allFinite()) throw InputError(where, "the ground truth is not finite");
  if (!predicted.allFinite())
    throw RuntimeFailure(where + ": the prediction is not finite");

  Vertices P = centred(predicted), Q = centred(groundTruth);
  const Vertices D = P - Q;

  // L2-V: this frame's mean vertex distance (#V is fixed, so the mean of frame means
  // is the mean over vertices and frames).
  const double frameL2V = D.rowwise().norm().mean();
  sums_.l2v += frameL2V;

  // L2-J: G is linear, so J(P) - J(Q) = J(P - Q); translation is in G's kernel.
  sums_.l2j += jacobians(G_, D).rowwise().norm().mean();

  // L2-N: atan2(|a x b|, a . b) is acos(clamp(a . b, -1, 1)) for unit a, b, without
  // acos's loss of precision near 0 and 180 degrees.
  const auto NP = faceNormals(P, F_), NQ = faceNormals(Q, F_);
  for (Eigen::Index f = 0; f < NP.rows(); ++f) {
    const Eigen::Vector3d a = NP.row(f).transpose(), b = NQ.row(f).transpose();
    if (a.squaredNorm() == 0 || b.squaredNorm() == 0) {
      ++sums_.degenerate;
      continue;
    }
    sums_.l2n += std::atan2(a.cross(b).norm(), a.dot(b)) * kDegPerRad;
    ++sums_.normalSamples;
  }

  // Jitter: second time-difference at the previous frame, t-1 = frame - 1.
  if (sums_.frames >= 2) {
    sums_.jitterPred += (P - 2 * prevPred_[0] + prevPred_[1]).rowwise().norm().mean();
    sums_.jitterGt += (Q - 2 * prevGt_[0] + prevGt_[1]).rowwise().norm().mean();
    ++sums_.jitterSamples;
  }
  prevPred_[1].swap(prevPred_[0]);
  prevPred_[0].swap(P);
  prevGt_[1].swap(prevGt_[0]);
  prevGt_[0].swap(Q);

  sums_.addDrift(size_t(sums_.frames / sums_.window), frameL2V, 1);
  ++sums_.frames;
}

MetricValues SequenceMetrics::result() const { return sums_.values(toCm_); }

void MetricsAggregator::add(const MetricValues& v) {
  if (v.frames <= 0) return;
  TRJ_ASSERT(v.drift_cm.size() == v.driftFrames.size(), "drift vectors of different lengths");
  if (count_ > 0 && v.windowSize != sums_.window)
    throw InputError("evaluation", "cannot pool metrics of different window sizes (" +
                                       std::to_string(sums_.window) + " and " +
                                       std::to_string(v.windowSize) + ")");
  sums_.window = v.windowSize;
  ++count_;
  sums_.frames += v.frames;
  sums_.l2v += v.l2v_cm * double(v.frames);
  sums_.l2j += v.l2j * double(v.frames);
  sums_.l2n += v.l2n_deg * double(v.normalSamples);
  sums_.normalSamples += v.normalSamples;
  sums_.degenerate += v.degenerateNormals;
  sums_.jitterPred += v.jitterPred_cm * double(v.jitterSamples);
  sums_.jitterGt += v.jitterGt_cm * double(v.jitterSamples);
  sums_.jitterSamples += v.jitterSamples;
  for (size_t k = 0; k < v.drift_cm.size(); ++k) sums_.addDrift(k, v.drift_cm[k] * double(v.driftFrames[k]), v.driftFrames[k]);
}

MetricValues MetricsAggregator::result() const { return sums_.values(1.0); }

void MetricSums::addDrift(size_t k, double sum, long count) {
  if (drift.size() <= k) {
    drift.resize(k + 1, 0.0);
    driftFrames.resize(k + 1, 0);
  }
  drift[k] += sum;
  driftFrames[k] += count;
}

MetricValues MetricSums::values(double lengthScale) const {
  MetricValues r;
  r.frames = frames;
  r.windowSize = window;
  r.normalSamples = normalSamples;
  r.degenerateNormals = degenerate;
  r.jitterSamples = jitterSamples;
  if (frames > 0) {
    r.l2v_cm = lengthScale * l2v / double(frames);
    r.l2j = l2j / double(frames);
  }
  if (normalSamples > 0) r.l2n_deg = l2n / double(normalSamples);
  if (jitterSamples > 0) {
    r.jitterPred_cm = lengthScale * jitterPred / double(jitterSamples);
    r.jitterGt_cm = lengthScale * jitterGt / double(jitterSamples);
    if (r.jitterGt_cm > 0)
      r.jitterRatio = r.jitterPred_cm / r.jitterGt_cm;
    else if (r.jitterPred_cm == 0)
      r.jitterRatio = 1.0;
  }
  r.driftFrames = driftFrames;
  r.drift_cm.resize(drift.size());
  for (size_t k = 0; k < drift.size(); ++k)
    r.drift_cm[k] = driftFrames[k] > 0 ? lengthScale * drift[k] / double(driftFrames[k]) : 0.0;
  return r;
}

}  // namespace trj
