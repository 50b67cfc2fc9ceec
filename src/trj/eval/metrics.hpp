// The evaluation metrics of `trj eval` (docs/method.md section 6), accumulated frame by
// frame so that long sequences never have to be held in memory, plus a jitter and a
// drift measure that make the paper's temporal claim testable.
//
// Eigen only: no LibTorch in this header or its source.
#pragma once

#include <Eigen/Core>
#include <Eigen/Sparse>
#include <optional>
#include <vector>

#include "trj/geometry/mesh.hpp"

namespace trj {

/// The metrics of one sequence, or of many pooled by MetricsAggregator. Plain data.
/// Lengths are in cm (input units times `unitsToCm`); every value is finite.
struct MetricValues {
  long frames = 0;           ///< frames evaluated
  int windowSize = 0;        ///< frames per drift window

  double l2v_cm = 0;         ///< L2-V: mean |x - x_gt| over vertices and frames, centred meshes
  double l2j = 0;            ///< L2-J: mean |J - J_gt|_F over faces and frames (unitless)
  double l2n_deg = 0;        ///< L2-N: mean normal angle in degrees over valid face-frames
  long normalSamples = 0;    ///< face-frames counted in l2n_deg (0: l2n_deg is meaningless)
  long degenerateNormals = 0;  ///< face-frames skipped: a zero-length normal in either mesh

  /// Mean |x_{t+1} - 2 x_t + x_{t-1}| over vertices and inner frames t, cm / frame^2,
  /// of the prediction and of the ground truth (both centred per frame).
  double jitterPred_cm = 0, jitterGt_cm = 0;
  long jitterSamples = 0;    ///< second differences counted: max(frames - 2, 0) per sequence
  /// jitterPred_cm / jitterGt_cm; 1 when both are 0; empty when there is no second
  /// difference or the ground truth is still (jitterGt_cm = 0) but the prediction is not.
  std::optional<double> jitterRatio;

  /// drift_cm[k] = L2-V over frames [k W, (k+1) W) (W = windowSize); the last window
  /// may be partial. driftFrames[k] is the number of frames that entered drift_cm[k]
  /// (pooled over sequences in an aggregate).
  std::vector<double> drift_cm;
  std::vector<long> driftFrames;
};

/// The running sums behind MetricValues, kept by SequenceMetrics (per frame) and
/// MetricsAggregator (per sequence): each mean is a sum over its own count.
struct MetricSums {
  long frames = 0;
  int window = 0;
  double l2v = 0, l2j = 0, l2n = 0;   ///< over frames, frames and normal samples
  long normalSamples = 0, degenerate = 0;
  double jitterPred = 0, jitterGt = 0;  ///< over jitter samples
  long jitterSamples = 0;
  std::vector<double> drift;          ///< per window: sum of its frames' L2-V
  std::vector<long> driftFrames;
  /// Adds `sum` over `frames` frames to drift window k (growing the windows).
  void addDrift(size_t k, double sum, long frames);
  /// The means; lengths (L2-V, jitter, drift) multiplied by `lengthScale`.
  MetricValues values(double lengthScale) const;
};

/// Streaming metrics of one predicted sequence against its ground truth. Feed frames
/// in time order with addFrame(); result() may be called at any time. State is O(#V)
/// (the last two centred frames of each mesh, for the second differences) plus one
/// number per window.
class SequenceMetrics {
 public:
  /// `rest`: the rest mesh (#V by 3, any unit) whose gradient operator defines the
  /// Jacobians of L2-J and whose faces are used for every frame. `windowSize`: frames
  /// per drift window (the model's window, 32 by default). `unitsToCm`: factor from
  /// the meshes' unit to cm (100 for metres).
  /// Throws InputError if the rest mesh has no faces, an index out of range, a
  /// non-finite coordinate or a zero-area face (its Jacobian is undefined), if
  /// windowSize < 1, or if unitsToCm is not finite and positive.
  SequenceMetrics(const Mesh& rest, int windowSize, double unitsToCm = 100);

  /// Adds the next frame. `predicted` and `groundTruth`: #V by 3 positions in the rest
  /// mesh's unit, same vertex order as the rest mesh; they need not be centred (each is
  /// centred here; centring twice is harmless).
  /// Throws InputError if a row count differs from the rest mesh's or the ground truth
  /// has a non-finite entry, RuntimeFailure if the prediction has one.
  void addFrame(const Vertices& predicted, const Vertices& groundTruth);

  /// Frames added so far.
  long frames() const { return sums_.frames; }

  /// The metrics of the frames added so far (all zero, no drift windows, no jitter
  /// ratio before the first frame).
  MetricValues result() const;

 private:
  Faces F_;
  Eigen::SparseMatrix<double> G_;
  double toCm_;
  MetricSums sums_;  // in input units (converted in result()); L2-N in degrees
  Vertices prevPred_[2], prevGt_[2];  // [0]: frame t-1, [1]: frame t-2 (centred)
};

/// Pools the metrics of many sequences (or of many aggregates: pooling is associative).
/// L2-V and L2-J are frame-weighted means; L2-N is weighted by valid face-frames (the
/// frame weighting when no normal is degenerate); the jitter values by their
/// second-difference counts, and the pooled ratio is the ratio of the pooled values;
/// drift window k is averaged over the sequences that reach it, weighted by the
/// frames each has in it (equal weights for full windows).
class MetricsAggregator {
 public:
  /// Adds one sequence's (or one aggregate's) metrics. Values with frames == 0 are
  /// ignored. Throws InputError if the window size differs from earlier values'.
  void add(const MetricValues& values);

  /// Number of add() calls with frames > 0.
  int count() const { return count_; }

  /// The pooled metrics (all zero when nothing was added).
  MetricValues result() const;

 private:
  int count_ = 0;
  MetricSums sums_;  // in cm, each value weighted by its count
};

}  // namespace trj
