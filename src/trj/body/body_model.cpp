#include "trj/body/body_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "trj/body/rotation.hpp"
#include "trj/core/error.hpp"

namespace trj {

namespace {

constexpr int64_t kUint32Max = 4294967295LL;

Skeleton skeletonFor(const std::vector<int>& parents) {
  int J = int(parents.size());
  Skeleton s;
  if (J == 24) s.names = smplSkeleton().names;
  else if (J == 52) s.names = smplhSkeleton().names;
  else
    for (int j = 0; j < J; ++j) s.names.push_back("joint" + std::to_string(j));
  s.parents = parents;
  return s;
}

NpyArray floatArray(const RowMatrixXd& m, std::vector<int64_t> shape, bool f32) {
  std::vector<double> v(m.data(), m.data() + m.size());
  return NpyArray::fromDoubles(v, std::move(shape), f32 ? DType::f4 : DType::f8);
}

}  // namespace

void validateBodyModel(const BodyModel& m, const std::string& where) {
  const int64_t V = m.v_template.rows(), J = m.skeleton.numJoints();
  validateParents(m.skeleton.parents, where + ": kintree_table");
  if (int64_t(m.skeleton.names.size()) != J)
    throw InputError(where, "skeleton has " + std::to_string(m.skeleton.names.size()) +
                                " names for " + std::to_string(J) + " joints");
  if (V < 1) throw InputError(where + ": v_template", "has no vertices");
  auto rows = [&](const RowMatrixXd& x, const char* name, int64_t r, int64_t c) {
    if (x.rows() != r || (c >= 0 && x.cols() != c))
      throw InputError(where + ": " + name,
                       "is " + std::to_string(x.rows()) + " x " + std::to_string(x.cols()) +
                           ", expected " + std::to_string(r) + " x " +
                           (c >= 0 ? std::to_string(c) : std::string("K")));
    if (!x.allFinite()) throw InputError(where + ": " + name, "contains a non-finite value");
  };
  rows(m.shapedirs, "shapedirs", 3 * V, -1);
  rows(m.posedirs, "posedirs", 3 * V, 9 * (J - 1));
  rows(m.J_regressor, "J_regressor", J, V);
  rows(m.weights, "weights", V, J);
  if (m.dmpl_eigvec.size() > 0) rows(m.dmpl_eigvec, "eigvec", 3 * V, -1);
  if (!m.v_template.allFinite()) throw InputError(where + ": v_template", "contains a non-finite value");
  for (Eigen::Index f = 0; f < m.faces.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.faces(f, k) < 0 || m.faces(f, k) >= V)
        throw InputError(where + ": f", "face " + std::to_string(f) + " has vertex index " +
                                            std::to_string(m.faces(f, k)) + " (the model has " +
                                            std::to_string(V) + " vertices)");
}

BodyModel loadBodyModel(const std::string& path) {
  const NpzReader npz(path);
  constexpr int64_t any = NpzReader::kAny;
  BodyModel m;

  // Joints first: the kintree fixes J.
  {
    const std::string where = npz.where("kintree_table");
    const std::vector<int64_t> k = npz.integers("kintree_table", {2, any}, "(2,J)");
    const int64_t J = int64_t(k.size()) / 2;
    if (J < 1) throw InputError(where, "has no joints");
    std::vector<int> parents(static_cast<size_t>(J));
    for (int64_t j = 0; j < J; ++j) {
      int64_t p = k[size_t(j)];
      if (j == 0) {
        if (p != -1 && p != kUint32Max)
          throw InputError(where, "the root's parent is " + std::to_string(p) +
                                      ", expected -1 or 4294967295");
        p = -1;
      } else if (p < 0 || p >= j) {
        throw InputError(where, "joint " + std::to_string(j) + " has parent " + std::to_string(p) +
                                    " (expected a joint before it)");
      }
      parents[size_t(j)] = int(p);
      if (k[size_t(J + j)] != j)
        throw InputError(where, "row 1 must list the joints 0..J-1 in order, column " +
                                    std::to_string(j) + " holds " + std::to_string(k[size_t(J + j)]));
    }
    m.skeleton = skeletonFor(parents);
  }
  const int64_t J = m.skeleton.numJoints();

  m.v_template = npz.matrix("v_template", {any, 3}, "(V,3)");
  if (m.v_template.rows() < 1) throw InputError(npz.where("v_template"), "has no vertices");
  const int64_t V = m.v_template.rows();
  const std::string vj = " (J = " + std::to_string(J) + " from kintree_table, V = " + std::to_string(V) +
                         " from v_template)";

  {
    const std::vector<int64_t> f = npz.integers("f", {any, 3}, "(F,3)");
    m.faces.resize(Eigen::Index(f.size() / 3), 3);
    for (size_t i = 0; i < f.size(); ++i) {
      if (f[i] < 0 || f[i] >= V)
        throw InputError(npz.where("f"), "face " + std::to_string(i / 3) + " has vertex index " +
                                             std::to_string(f[i]) + " (v_template has " +
                                             std::to_string(V) + " vertices)");
      m.faces.data()[i] = int(f[i]);
    }
  }

  m.shapedirs = npz.matrix("shapedirs", {V, 3, any}, "(" + std::to_string(V) + ",3,S)" + vj);
  m.posedirs = npz.matrix("posedirs", {V, 3, 9 * (J - 1)},
                          "(" + std::to_string(V) + ",3," + std::to_string(9 * (J - 1)) + "): 9 (J - 1) components" + vj);
  m.J_regressor = npz.matrix("J_regressor", {J, V},
                             "(" + std::to_string(J) + "," + std::to_string(V) + ") dense" + vj +
                                 "; scipy.sparse is not supported");
  m.weights = npz.matrix("weights", {V, J}, "(" + std::to_string(V) + "," + std::to_string(J) + ")" + vj);
  if (npz.has("eigvec")) m.dmpl_eigvec = npz.matrix("eigvec", {V, 3, any}, "(" + std::to_string(V) + ",3,D)" + vj);
  if (npz.has("gender")) {  // a gender that is not a string is ignored
    const DType g = npz.entry("gender").dtype;
    if (g == DType::unicode || g == DType::bytes) m.gender = npz.text("gender");
  }
  return m;
}

void loadDmpl(BodyModel& model, const std::string& path) {
  const NpzReader npz(path);
  const int64_t V = model.numVertices();
  model.dmpl_eigvec = npz.matrix("eigvec", {V, 3, NpzReader::kAny},
                                 "(" + std::to_string(V) + ",3,D) (V = " + std::to_string(V) +
                                     " vertices, as in the body model)");
}

void saveBodyModel(const BodyModel& m, const std::string& path, const BodyModelFileOptions& o) {
  validateBodyModel(m, "saveBodyModel(" + path + ")");
  TRJ_ASSERT(o.index_dtype == DType::i4 || o.index_dtype == DType::i8 || o.index_dtype == DType::u4,
             "index dtype must be i4, i8 or u4");
  const int64_t V = m.numVertices(), J = m.numJoints(), F = m.faces.rows();
  NpzArchive a;
  a["v_template"] = floatArray(m.v_template, {V, 3}, o.float32);
  std::vector<int64_t> f(m.faces.data(), m.faces.data() + m.faces.size());
  a["f"] = NpyArray::fromInt64(f, {F, 3}, o.index_dtype);
  a["shapedirs"] = floatArray(m.shapedirs, {V, 3, int64_t(m.shapedirs.cols())}, o.float32);
  a["posedirs"] = floatArray(m.posedirs, {V, 3, int64_t(m.posedirs.cols())}, o.float32);
  a["J_regressor"] = floatArray(m.J_regressor, {J, V}, o.float32);
  a["weights"] = floatArray(m.weights, {V, J}, o.float32);
  std::vector<int64_t> k(size_t(2 * J));
  for (int64_t j = 0; j < J; ++j) {
    int p = m.skeleton.parents[size_t(j)];
    k[size_t(j)] = p >= 0 ? p : (o.index_dtype == DType::u4 ? kUint32Max : -1);
    k[size_t(J + j)] = j;
  }
  a["kintree_table"] = NpyArray::fromInt64(k, {2, J}, o.index_dtype);
  if (m.dmpl_eigvec.size() > 0)
    a["eigvec"] = floatArray(m.dmpl_eigvec, {V, 3, int64_t(m.dmpl_eigvec.cols())}, o.float32);
  a["gender"] = NpyArray::fromString(m.gender, true);
  writeNpz(path, a, o.compress);
}

void saveDmpl(const BodyModel& m, const std::string& path, bool compress) {
  const int64_t V = m.numVertices();
  TRJ_ASSERT(m.dmpl_eigvec.rows() == 3 * V && m.dmpl_eigvec.cols() > 0,
             "saveDmpl needs (3V) x D DMPL components");
  NpzArchive a;
  a["eigvec"] = floatArray(m.dmpl_eigvec, {V, 3, int64_t(m.dmpl_eigvec.cols())}, false);
  writeNpz(path, a, compress);
}

// ---- forward pass ---------------------------------------------------------------

BodyPoser::BodyPoser(const BodyModel& model, const Eigen::VectorXd& betas) : model_(&model) {
  const int V = model.numVertices(), J = model.numJoints(), S = model.numShapes();
  TRJ_ASSERT(model.shapedirs.rows() == 3 * V && model.J_regressor.rows() == J &&
                 model.J_regressor.cols() == V && model.weights.rows() == V &&
                 model.weights.cols() == J && model.posedirs.rows() == 3 * V &&
                 model.posedirs.cols() == 9 * (J - 1),
             "BodyPoser: inconsistent body model (use validateBodyModel)");
  if (!betas.allFinite()) throw InputError("betas", "contain a non-finite value");
  const int used = std::min<int>(S, int(betas.size()));
  Eigen::VectorXd shaped = Eigen::Map<const Eigen::VectorXd>(model.v_template.data(), 3 * V);
  if (used > 0) shaped.noalias() += model.shapedirs.leftCols(used) * betas.head(used);
  v_shaped_ = Eigen::Map<const Vertices>(shaped.data(), V, 3);
  joints_ = model.J_regressor * v_shaped_;

  const int D = int(model.dmpl_eigvec.cols());
  if (model.dmpl_eigvec.rows() == 3 * V && D > 0) {
    dmpl_joints_.resize(3 * J, D);
    for (int d = 0; d < D; ++d) {
      Eigen::VectorXd col = model.dmpl_eigvec.col(d);
      RowMatrixXd jd = model.J_regressor * Eigen::Map<const RowMatrixXd>(col.data(), V, 3);
      dmpl_joints_.col(d) = Eigen::Map<const Eigen::VectorXd>(jd.data(), 3 * J);
    }
  }
  use_posedirs_ = model.posedirs.size() > 0 && model.posedirs.cwiseAbs().maxCoeff() > 0.0;

  w_start_.assign(size_t(V) + 1, 0);
  for (int v = 0; v < V; ++v) {
    for (int j = 0; j < J; ++j) {
      double w = model.weights(v, j);
      if (w != 0.0) {
        w_joint_.push_back(j);
        w_value_.push_back(w);
      }
    }
    w_start_[size_t(v) + 1] = int(w_joint_.size());
  }
}

namespace {
constexpr int kBlock = 32;  // frames per pose-blend matrix product
}

void BodyPoser::poseSequence(const RowMatrixXd& poses, const RowMatrixXd& trans,
                             const RowMatrixXd& dmpls,
                             const std::function<void(int, const BodyOutput&)>& sink) const {
  const int J = model_->numJoints(), N = int(poses.rows());
  if (poses.cols() != 3 * J)
    throw InputError("pose", "has " + std::to_string(poses.cols()) + " values per frame, the body model has " +
                                 std::to_string(J) + " joints (expected " + std::to_string(3 * J) + ")");
  if (trans.rows() != N || trans.cols() != 3)
    throw InputError("trans", "is " + std::to_string(trans.rows()) + " x " + std::to_string(trans.cols()) +
                                  ", expected " + std::to_string(N) + " x 3");
  if (dmpls.size() > 0 && dmpls.rows() != N)
    throw InputError("dmpls", "has " + std::to_string(dmpls.rows()) + " frames, expected " + std::to_string(N));
  if (!poses.allFinite()) throw InputError("pose", "contains a non-finite value");
  if (!trans.allFinite()) throw InputError("trans", "contains a non-finite value");
  if (!dmpls.allFinite()) throw InputError("dmpls", "contains a non-finite value");
  const int dcols = dmpls.size() > 0 ? int(dmpls.cols()) : 0;
  for (int b = 0; b < N; b += kBlock) {
    int count = std::min(kBlock, N - b);
    poseBlock(poses.data() + size_t(b) * size_t(3 * J), trans.data() + size_t(b) * 3,
              dcols ? dmpls.data() + size_t(b) * size_t(dcols) : nullptr, count, dcols, sink, b);
  }
}

void BodyPoser::poseBlock(const double* poses, const double* trans, const double* dmpls, int count,
                          int dmplCols, const std::function<void(int, const BodyOutput&)>& sink,
                          int firstFrame) const {
  const BodyModel& m = *model_;
  const int V = m.numVertices(), J = m.numJoints(), P = 9 * (J - 1);
  const std::vector<int>& parents = m.skeleton.parents;
  const int D = int(dmpl_joints_.cols());
  const int dUsed = std::min(D, dmplCols);

  std::vector<Eigen::Matrix3d> R(size_t(J) * size_t(count));
  for (int b = 0; b < count; ++b)
    for (int j = 0; j < J; ++j)
      R[size_t(b) * size_t(J) + size_t(j)] =
          axisAngleToMatrix(Eigen::Map<const Eigen::Vector3d>(poses + size_t(b) * size_t(3 * J) + 3 * j));

  // Pose blend shapes for the whole block: (3V x P) (P x count).
  Eigen::MatrixXd offsets;
  if (use_posedirs_) {
    Eigen::MatrixXd feat(P, count);
    for (int b = 0; b < count; ++b)
      for (int j = 1; j < J; ++j) {
        const Eigen::Matrix3d& r = R[size_t(b) * size_t(J) + size_t(j)];
        for (int i = 0; i < 3; ++i)
          for (int k = 0; k < 3; ++k) feat(9 * (j - 1) + 3 * i + k, b) = r(i, k) - (i == k ? 1.0 : 0.0);
      }
    offsets.noalias() = m.posedirs * feat;
  }

  BodyOutput out;
  out.verts.resize(V, 3);
  out.joints.resize(J, 3);
  out.transforms.assign(size_t(J), Eigen::Matrix4d::Identity());
  std::vector<Eigen::Matrix<double, 3, 4>> A(static_cast<size_t>(J));
  RowMatrixXd jointsRest(J, 3);
  Eigen::VectorXd shapedD;  // 3V, when DMPL coefficients are given
  for (int b = 0; b < count; ++b) {
    const Eigen::Vector3d t(trans[3 * b], trans[3 * b + 1], trans[3 * b + 2]);
    const double* vs = v_shaped_.data();
    jointsRest = joints_;
    if (dUsed > 0) {
      Eigen::Map<const Eigen::VectorXd> d(dmpls + size_t(b) * size_t(dmplCols), dUsed);
      shapedD = Eigen::Map<const Eigen::VectorXd>(v_shaped_.data(), 3 * V);
      shapedD.noalias() += m.dmpl_eigvec.leftCols(dUsed) * d;
      Eigen::VectorXd dj = dmpl_joints_.leftCols(dUsed) * d;
      jointsRest += Eigen::Map<const RowMatrixXd>(dj.data(), J, 3);
      vs = shapedD.data();
    }
    // Global transforms G_j and the rest-relative skinning transforms A_j = G_j [I, -J_j].
    for (int j = 0; j < J; ++j) {
      const Eigen::Matrix3d& r = R[size_t(b) * size_t(J) + size_t(j)];
      Eigen::Vector3d Jj = jointsRest.row(j).transpose();
      Eigen::Matrix4d L = Eigen::Matrix4d::Identity();
      L.topLeftCorner<3, 3>() = r;
      if (parents[size_t(j)] < 0) {
        L.topRightCorner<3, 1>() = Jj;
        out.transforms[size_t(j)] = L;
      } else {
        int p = parents[size_t(j)];
        L.topRightCorner<3, 1>() = Jj - jointsRest.row(p).transpose();
        out.transforms[size_t(j)] = out.transforms[size_t(p)] * L;
      }
      const Eigen::Matrix4d& G = out.transforms[size_t(j)];
      A[size_t(j)].leftCols<3>() = G.topLeftCorner<3, 3>();
      A[size_t(j)].col(3) = G.topRightCorner<3, 1>() - G.topLeftCorner<3, 3>() * Jj;
    }
    const double* off = use_posedirs_ ? offsets.col(b).data() : nullptr;
    for (int v = 0; v < V; ++v) {
      Eigen::Vector3d p(vs[3 * v], vs[3 * v + 1], vs[3 * v + 2]);
      if (off) p += Eigen::Vector3d(off[3 * v], off[3 * v + 1], off[3 * v + 2]);
      Eigen::Matrix<double, 3, 4> T = Eigen::Matrix<double, 3, 4>::Zero();
      for (int k = w_start_[size_t(v)]; k < w_start_[size_t(v) + 1]; ++k)
        T += w_value_[size_t(k)] * A[size_t(w_joint_[size_t(k)])];
      out.verts.row(v) = (T.leftCols<3>() * p + T.col(3) + t).transpose();
    }
    for (int j = 0; j < J; ++j) {
      out.transforms[size_t(j)].topRightCorner<3, 1>() += t;
      out.joints.row(j) = out.transforms[size_t(j)].topRightCorner<3, 1>().transpose();
    }
    sink(firstFrame + b, out);
  }
}

std::vector<Vertices> BodyPoser::poseSequence(const RowMatrixXd& poses, const RowMatrixXd& trans,
                                              const RowMatrixXd& dmpls) const {
  std::vector<Vertices> result(size_t(poses.rows()));
  poseSequence(poses, trans, dmpls, [&](int f, const BodyOutput& o) { result[size_t(f)] = o.verts; });
  return result;
}

BodyOutput BodyPoser::pose(const RowMatrixXd& pose, const Eigen::Vector3d& trans,
                           const Eigen::VectorXd& dmpls) const {
  const int J = model_->numJoints();
  RowMatrixXd row;
  if (pose.rows() == J && pose.cols() == 3) row = Eigen::Map<const RowMatrixXd>(pose.data(), 1, 3 * J);
  else if (pose.rows() == 1 && pose.cols() == 3 * J) row = pose;
  else
    throw InputError("pose", "is " + std::to_string(pose.rows()) + " x " + std::to_string(pose.cols()) +
                                 ", expected " + std::to_string(J) + " x 3 or 1 x " + std::to_string(3 * J));
  RowMatrixXd t = trans.transpose();
  RowMatrixXd d;
  if (dmpls.size() > 0) d = dmpls.transpose();
  BodyOutput result;
  poseSequence(row, t, d, [&](int, const BodyOutput& o) { result = o; });
  return result;
}

BodyOutput forward(const BodyModel& model, const Eigen::VectorXd& betas, const RowMatrixXd& pose,
                   const Eigen::Vector3d& trans, const Eigen::VectorXd& dmpls) {
  return BodyPoser(model, betas).pose(pose, trans, dmpls);
}

RowMatrixXd restJoints(const BodyModel& model, const Eigen::VectorXd& betas) {
  return BodyPoser(model, betas).restJoints();
}

RowMatrixXd mapPoses(const RowMatrixXd& poses, const Skeleton& from, const Skeleton& to,
                     const std::string& where) {
  const int Jf = from.numJoints(), Jt = to.numJoints();
  if (poses.cols() != 3 * Jf)
    throw InputError(where, "poses have " + std::to_string(poses.cols()) + " columns, expected 3 x " +
                                std::to_string(Jf) + " joints");
  if (Jf == Jt && from.parents == to.parents) return poses;
  const bool fromSmplh = Jf == 52 && from.parents == smplhSkeleton().parents;
  const bool fromSmpl = Jf == 24 && from.parents == smplSkeleton().parents;
  const bool toSmplh = Jt == 52 && to.parents == smplhSkeleton().parents;
  const bool toSmpl = Jt == 24 && to.parents == smplSkeleton().parents;
  if ((fromSmplh && toSmpl) || (fromSmpl && toSmplh)) {
    RowMatrixXd out = RowMatrixXd::Zero(poses.rows(), 3 * Jt);
    out.leftCols(66) = poses.leftCols(66);  // joints 0-21 are shared
    return out;
  }
  throw InputError(where, "cannot map a motion of " + std::to_string(Jf) + " joints onto a body of " +
                              std::to_string(Jt) +
                              " joints (supported: same tree, SMPL-H 52 <-> SMPL 24)");
}

RowMatrixXd posesForModel(const Motion& motion, const BodyModel& model) {
  return mapPoses(motion.poses, motion.skeleton, model.skeleton, "motion '" + motion.name + "'");
}

}  // namespace trj
