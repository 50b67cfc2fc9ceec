#include "trj/body/builtin_body.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

#include "trj/body/builtin_humanoid.hpp"
#include "trj/body/builtin_subdivision.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace trj {
namespace builtin_detail {

/// Catmull-Clark steps computed exactly; samples between their limit points are
/// bilinear (at most 16 / kBuiltinMaxGrid = 2 level-4 quads per output edge).
constexpr int kLevels = 4;
constexpr double kMeanHeight = 1.70;

struct BuiltinSurface {
  LimitSampling sampling;
  Eigen::PartialPivLU<Eigen::MatrixXd> cageSolve;  ///< of sampling.cageLimit
  Frame frame;

  /// Surface vertices for cage targets T (V0 x 3): W * cageLimit^-1 * T.
  Vertices surface(const Vertices& T) const {
    Eigen::MatrixXd C = cageSolve.solve(Eigen::MatrixXd(T));
    Vertices V = sampling.W * C;
    return V;
  }
};

namespace {

std::shared_ptr<BuiltinSurface> makeSurface(int grid, const Frame& frame) {
  const HumanoidCage& cage = humanoidCage();
  auto s = std::make_shared<BuiltinSurface>();
  s->sampling = sampleLimitSurface(cage.quads, cage.numVertices(), grid, kLevels);
  s->cageSolve.compute(Eigen::MatrixXd(s->sampling.cageLimit));
  s->frame = frame;
  return s;
}

/// Floor and scale of the mean body, measured once on the finest sampling so that
/// every resolution shares one surface.
const Frame& meanBodyFrame() {
  static const Frame frame = [] {
    auto s = makeSurface(1 << kLevels, Frame{});
    Vertices V = s->surface(cageTargets(humanoidCage(), Eigen::VectorXd::Zero(kShapeParams), Frame{}));
    double lo = V.col(1).minCoeff(), hi = V.col(1).maxCoeff();
    TRJ_ASSERT(hi - lo > 1.0 && hi - lo < 2.5, "builtin body: implausible design height");
    return Frame{-lo, kMeanHeight / (hi - lo)};
  }();
  return frame;
}

Eigen::VectorXd paddedParams(const Eigen::VectorXd& p, const std::string& where) {
  if (p.size() > kShapeParams)
    throw InputError(where, "got " + std::to_string(p.size()) + " shape coefficients, the built-in body has " +
                                std::to_string(kShapeParams));
  if (!p.allFinite()) throw InputError(where, "shape coefficients must be finite");
  Eigen::VectorXd q = Eigen::VectorXd::Zero(kShapeParams);
  q.head(p.size()) = p;
  return q;
}

/// Non-negative weights w (sum 1) over the points P (k x 3) with P^T w = j, as close
/// to uniform as possible: least-norm deviation from 1/k with an active set that
/// drops negative weights. Falls back to the signed least-norm solution if the
/// non-negative one does not exist.
Eigen::VectorXd regressionWeights(const Eigen::MatrixXd& P, const Eigen::Vector3d& j) {
  const int k = int(P.rows());
  auto solve = [&](const std::vector<int>& idx, Eigen::VectorXd& w) {
    const int m = int(idx.size());
    Eigen::MatrixXd A(4, m);
    for (int i = 0; i < m; ++i) {
      A.block<3, 1>(0, i) = P.row(idx[size_t(i)]).transpose();
      A(3, i) = 1.0;
    }
    Eigen::VectorXd u = Eigen::VectorXd::Constant(m, 1.0 / m);
    Eigen::Vector4d b(j.x(), j.y(), j.z(), 1.0);
    Eigen::Matrix4d AAt = A * A.transpose();
    Eigen::FullPivLU<Eigen::Matrix4d> lu(AAt);
    if (lu.rank() < 4) return false;
    Eigen::VectorXd wi = u + A.transpose() * lu.solve(b - A * u);
    if ((A * wi - b).norm() > 1e-9) return false;
    w = Eigen::VectorXd::Zero(k);
    for (int i = 0; i < m; ++i) w[idx[size_t(i)]] = wi[i];
    return true;
  };
  std::vector<int> idx(static_cast<size_t>(k));
  std::iota(idx.begin(), idx.end(), 0);
  Eigen::VectorXd full;
  TRJ_ASSERT(solve(idx, full), "builtin body: joint regressor points are degenerate");
  // Drop the most negative weight and re-solve until none is negative.
  Eigen::VectorXd w = full;
  while (w.minCoeff() < 0 && idx.size() > 4) {
    Eigen::Index worst;
    w.minCoeff(&worst);
    std::vector<int> keep;
    for (int i : idx)
      if (i != int(worst)) keep.push_back(i);
    Eigen::VectorXd next;
    if (!solve(keep, next)) break;
    idx = std::move(keep);
    w = std::move(next);
  }
  return w.minCoeff() >= 0 ? w : full;
}

RowMatrixXd buildRegressor(const LimitSampling& s, const HumanoidCage& cage, const Vertices& V,
                           const RowMatrix& joints) {
  RowMatrixXd R = RowMatrixXd::Zero(kJoints, s.numVertices);
  const auto& loops = jointLoops();
  for (int j = 0; j < kJoints; ++j) {
    std::set<int> cand;
    for (const std::string& name : loops[size_t(j)]) {
      const std::vector<int>& loop = cage.loops.at(name);
      for (size_t i = 0; i < loop.size(); ++i)
        for (int v : s.edgeSamples(loop[i], loop[(i + 1) % loop.size()])) cand.insert(v);
    }
    // Lateral joints use the vertices on their own side of the body.
    const double side = joints(j, 0);
    std::vector<int> ids;
    for (int v : cand)
      if (std::abs(side) < 1e-9 || V(v, 0) * side > 0) ids.push_back(v);
    Eigen::MatrixXd P(Eigen::Index(ids.size()), 3);
    for (size_t i = 0; i < ids.size(); ++i) P.row(Eigen::Index(i)) = V.row(ids[i]);
    Eigen::VectorXd w = regressionWeights(P, joints.row(j).transpose());
    for (size_t i = 0; i < ids.size(); ++i) R(j, ids[i]) = w[Eigen::Index(i)];
  }
  return R;
}

/// Keeps the 4 largest weights of each row (ties: lower joint first), drops those
/// below 1e-3 and renormalises.
RowMatrixXd pruneWeights(const RowMatrixXd& W) {
  RowMatrixXd out = RowMatrixXd::Zero(W.rows(), W.cols());
  std::vector<int> order(size_t(W.cols()));
  for (Eigen::Index v = 0; v < W.rows(); ++v) {
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return W(v, a) > W(v, b); });
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      double x = W(v, order[size_t(k)]);
      if (x < 1e-3) break;
      out(v, order[size_t(k)]) = x;
      sum += x;
    }
    TRJ_ASSERT(sum > 0.5, "builtin body: skinning weights lost their mass");
    out.row(v) /= sum;
  }
  return out;
}

uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace
}  // namespace builtin_detail

using namespace builtin_detail;

const std::vector<BuiltinShapeInfo>& builtinShapes() {
  static const std::vector<BuiltinShapeInfo> info = {
      {"height", "+4% overall scale about the floor (about +7 cm)"},
      {"girth", "+7% horizontal size of torso, limbs, neck and shoulder span (heavier build)"},
      {"leg_length", "+3.5% hip-to-floor length (the upper body rises about 3 cm)"},
      {"torso_length", "+4% pelvis-to-neck length"},
      {"arm_length", "+4% shoulder-to-wrist length"},
      {"shoulder_width", "+6% shoulder and collar width"},
      {"hip_width", "+6% hip width and leg spacing"},
      {"belly", "+2 cm belly forward at the waist"},
      {"chest", "+1.6 cm chest forward"},
      {"buttocks", "+1.6 cm buttocks backward"},
      {"head_size", "+5% head"},
      {"neck_length", "+10% of the upper neck (head about +3 mm higher)"},
      {"thigh_girth", "+8% thigh girth"},
      {"arm_girth", "+8% upper arm and forearm girth"},
      {"foot_length", "+5% foot length"},
      {"hand_size", "+6% hand"},
  };
  return info;
}

int builtinFaceCount(int grid) {
  TRJ_ASSERT(grid >= 1 && grid <= kBuiltinMaxGrid, "builtin grid out of range");
  return 2 * int(humanoidCage().quads.size()) * grid * grid;
}

int builtinGridForFaces(int targetFaces) {
  if (targetFaces < 1)
    throw InputError("built-in body", "target face count must be positive, got " + std::to_string(targetFaces));
  int best = 1;
  double bestErr = 1e300;
  for (int n = 1; n <= kBuiltinMaxGrid; ++n) {
    double err = std::abs(std::log(double(builtinFaceCount(n)) / targetFaces));
    if (err < bestErr - 1e-12) {
      best = n;
      bestErr = err;
    }
  }
  return best;
}

std::vector<int> builtinFaceCounts() {
  std::vector<int> c;
  for (int n = 1; n <= kBuiltinMaxGrid; ++n) c.push_back(builtinFaceCount(n));
  return c;
}

BuiltinBody makeBuiltinBody(const BuiltinBodyOptions& options) {
  const std::string where = "built-in body";
  if (options.numShapes < 1 || options.numShapes > kBuiltinShapeCount)
    throw InputError(where, "numShapes must be in [1, " + std::to_string(kBuiltinShapeCount) + "], got " +
                                std::to_string(options.numShapes));
  const int grid = builtinGridForFaces(options.targetFaces);
  const HumanoidCage& cage = humanoidCage();
  const Frame& frame = meanBodyFrame();
  auto surf = makeSurface(grid, frame);
  const LimitSampling& s = surf->sampling;

  BuiltinBody body;
  body.grid = grid;
  body.surface = surf;
  BodyModel& m = body.model;
  m.skeleton = smplSkeleton();
  m.gender = "neutral";
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(kShapeParams);
  m.v_template = surf->surface(cageTargets(cage, zero, frame));
  m.faces = triangulateShorterDiagonal(s, m.v_template);
  const int V = m.numVertices(), S = options.numShapes;

  // shapedirs: central differences of the exact shape function at zero. The cage
  // solve and the sampling are linear, so differencing the targets is enough.
  const double h = 1e-4;
  m.shapedirs.resize(3 * V, S);
  for (int i = 0; i < S; ++i) {
    Eigen::VectorXd p = zero, q = zero;
    p[i] = h;
    q[i] = -h;
    Vertices dT = (cageTargets(cage, p, frame) - cageTargets(cage, q, frame)) / (2 * h);
    Vertices d = surf->surface(dT);
    m.shapedirs.col(i) = Eigen::Map<const Eigen::VectorXd>(d.data(), 3 * V);
  }
  m.posedirs = RowMatrixXd::Zero(3 * V, 9 * (kJoints - 1));
  m.weights = pruneWeights(s.W * cageWeights(cage));
  m.J_regressor = buildRegressor(s, cage, m.v_template, designJoints(zero, frame));
  body.softness = (s.W * cageSoftness(cage)).cwiseMax(0.0).cwiseMin(1.0);
  validateBodyModel(m, where);
  return body;
}

Vertices builtinShapedVertices(const BuiltinBody& body, const Eigen::VectorXd& betas) {
  const BodyModel& m = body.model;
  if (betas.size() > m.numShapes())
    throw InputError("built-in body", "got " + std::to_string(betas.size()) + " betas, the model has " +
                                          std::to_string(m.numShapes()));
  if (!betas.allFinite()) throw InputError("built-in body", "betas must be finite");
  Vertices V = m.v_template;
  if (betas.size() > 0) {
    Eigen::VectorXd d = m.shapedirs.leftCols(betas.size()) * betas;
    V += Eigen::Map<const Vertices>(d.data(), V.rows(), 3);
  }
  return V;
}

Mesh builtinMesh(int targetFaces, const Eigen::VectorXd& betas) {
  BuiltinBodyOptions o;
  o.targetFaces = targetFaces;
  BuiltinBody b = makeBuiltinBody(o);
  return {builtinShapedVertices(b, betas), b.model.faces};
}

Vertices builtinExactVertices(const BuiltinBody& body, const Eigen::VectorXd& params) {
  TRJ_ASSERT(body.surface != nullptr, "builtinExactVertices needs a body from makeBuiltinBody");
  Eigen::VectorXd p = paddedParams(params, "built-in body");
  return body.surface->surface(cageTargets(humanoidCage(), p, body.surface->frame));
}

RowMatrixXd builtinDesignJoints(const Eigen::VectorXd& params) {
  return designJoints(paddedParams(params, "built-in body"), meanBodyFrame());
}

Eigen::VectorXd sampleBuiltinBetas(uint64_t seed, int count, double stddev, double clampAt) {
  if (count < 0 || !(stddev >= 0) || !(clampAt >= 0) || !std::isfinite(stddev))
    throw InputError("built-in body", "sampleBuiltinBetas: bad count, stddev or clamp");
  uint64_t state = seed;
  Eigen::VectorXd b(count);
  for (int i = 0; i < count; i += 2) {
    // Box-Muller on two 53-bit uniforms in (0, 1].
    double u1 = (double(splitmix64(state) >> 11) + 1.0) * 0x1.0p-53;
    double u2 = double(splitmix64(state) >> 11) * 0x1.0p-53;
    double r = std::sqrt(-2.0 * std::log(u1));
    const double twoPi = 6.283185307179586;
    b[i] = r * std::cos(twoPi * u2);
    if (i + 1 < count) b[i + 1] = r * std::sin(twoPi * u2);
  }
  return (stddev * b).cwiseMax(-clampAt).cwiseMin(clampAt);
}

void saveBuiltinBody(const BuiltinBody& body, const std::string& npzPath, const BodyModelFileOptions& options) {
  TRJ_ASSERT(body.softness.size() == body.model.numVertices(), "builtin body: softness size mismatch");
  // saveBodyModel writes the standard entries; 'softness' is added to the same
  // archive, written atomically again.
  saveBodyModel(body.model, npzPath, options);
  NpzArchive a = readNpz(npzPath);
  std::vector<double> soft(body.softness.data(), body.softness.data() + body.softness.size());
  a["softness"] = NpyArray::fromDoubles(soft, {int64_t(soft.size())}, DType::f8);
  writeNpz(npzPath, a, options.compress);
}

BuiltinBody loadBuiltinBody(const std::string& npzPath) {
  BuiltinBody b;
  b.model = loadBodyModel(npzPath);
  const NpzReader npz(npzPath);
  if (!npz.has("softness")) {
    b.softness = softnessFromWeights(b.model);
    return b;
  }
  const int64_t V = b.model.numVertices();
  const std::vector<double> v = npz.doubles("softness", {V}, "(" + std::to_string(V) + ",) (one value per vertex)");
  b.softness = Eigen::Map<const Eigen::VectorXd>(v.data(), Eigen::Index(v.size()));
  if (b.softness.minCoeff() < 0 || b.softness.maxCoeff() > 1)
    throw InputError(npz.where("softness"), "holds values from " + std::to_string(b.softness.minCoeff()) + " to " +
                                                std::to_string(b.softness.maxCoeff()) + ", expected values in [0, 1]");
  return b;
}

Eigen::VectorXd softnessFromWeights(const BodyModel& model) {
  static const std::vector<std::pair<std::string, double>> table = {
      {"pelvis", 0.7},         {"spine1", 0.7},         {"spine2", 0.6},       {"spine3", 0.35},
      {"left_hip", 0.55},      {"right_hip", 0.55},     {"left_knee", 0.15},   {"right_knee", 0.15},
      {"left_collar", 0.2},    {"right_collar", 0.2},   {"left_shoulder", 0.4}, {"right_shoulder", 0.4},
      {"left_elbow", 0.1},     {"right_elbow", 0.1},    {"neck", 0.05}};
  Eigen::VectorXd js = Eigen::VectorXd::Zero(model.numJoints());
  for (const auto& [name, x] : table) {
    int j = model.skeleton.find(name);
    if (j >= 0) js[j] = x;
  }
  Eigen::VectorXd s = model.weights * js;
  return s.cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace trj
