#include "trj/body/amass.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "trj/body/body_model.hpp"
#include "trj/body/rotation.hpp"
#include "trj/core/error.hpp"
#include "trj/io/npy.hpp"

namespace trj {

namespace {

std::string cleanGender(std::string g) {
  while (!g.empty() && (g.back() == ' ' || g.back() == '\0')) g.pop_back();
  // str(b'male') == "b'male'": files written by scripts that formatted bytes.
  if (g.size() >= 3 && g[0] == 'b' && (g[1] == '\'' || g[1] == '"') && g.back() == g[1])
    g = g.substr(2, g.size() - 3);
  return g;
}

/// Axis-angle of `q`, choosing among the equivalent vectors n (theta + 2 pi k) the one
/// closest to `near`.
Eigen::Vector3d continuousAxisAngle(const Eigen::Quaterniond& q, const Eigen::Vector3d& near) {
  Eigen::Vector3d aa = quaternionToAxisAngle(q);
  double theta = aa.norm();
  if (theta < 1e-9) return aa;
  Eigen::Vector3d n = aa / theta, best = aa;
  for (int k = -2; k <= 2; ++k) {
    Eigen::Vector3d c = n * (theta + 2.0 * M_PI * k);
    if ((c - near).squaredNorm() < (best - near).squaredNorm()) best = c;
  }
  return best;
}

void checkFrames(const Motion& m, const std::string& where) {
  const int N = m.numFrames();
  if (m.poses.cols() != 3 * m.numJoints())
    throw InputError(where, "poses have " + std::to_string(m.poses.cols()) + " columns for " +
                                std::to_string(m.numJoints()) + " joints");
  if (m.trans.rows() != N || m.trans.cols() != 3)
    throw InputError(where, "trans is " + std::to_string(m.trans.rows()) + " x " +
                                std::to_string(m.trans.cols()) + ", expected " + std::to_string(N) + " x 3");
  if (m.dmpls.size() > 0 && m.dmpls.rows() != N)
    throw InputError(where, "dmpls have " + std::to_string(m.dmpls.rows()) + " frames, poses " +
                                std::to_string(N));
}

}  // namespace

Motion loadAmass(const std::string& path) {
  const NpzReader npz(path);
  constexpr int64_t any = NpzReader::kAny;
  Motion m;
  m.skeleton = smplhSkeleton();
  m.name = std::filesystem::path(path).stem().string();

  RowMatrixXd poses = npz.matrix("poses", {{any, 156}, {any, 165}}, "(N,156) SMPL-H or (N,165) SMPL-X axis-angle");
  const int64_t N = poses.rows();
  if (N < 1) throw InputError(npz.where("poses"), "has no frames");
  if (poses.cols() == 156) {
    m.poses = std::move(poses);
  } else {
    m.poses.resize(N, 156);
    m.poses.leftCols(66) = poses.leftCols(66);          // body joints 0-21
    m.poses.middleCols(66, 90) = poses.middleCols(75, 90);  // hands: SMPL-X 25-54 -> 22-51
  }
  m.trans = npz.matrix("trans", {N, 3}, "(" + std::to_string(N) + ",3) (one row per pose)");

  const std::vector<double> betas = npz.doubles("betas", {{any}, {1, any}}, "(S,) with S >= 1");
  if (betas.empty()) throw InputError(npz.where("betas"), "is empty, expected (S,) with S >= 1");
  m.betas = Eigen::Map<const Eigen::VectorXd>(betas.data(), Eigen::Index(betas.size()));

  const char* rate = npz.has("mocap_framerate") ? "mocap_framerate"
                     : npz.has("mocap_frame_rate") ? "mocap_frame_rate" : nullptr;
  if (!rate) throw InputError(path, "missing entry 'mocap_framerate' (or 'mocap_frame_rate' in SMPL-X files)");
  m.fps = npz.number(rate);
  if (!(m.fps > 0)) throw InputError(npz.where(rate), "is " + std::to_string(m.fps) + ", expected a positive frame rate");

  if (npz.has("dmpls")) m.dmpls = npz.matrix("dmpls", {N, any}, "(" + std::to_string(N) + ",D) (one row per pose)");
  if (npz.has("gender")) {
    m.gender = cleanGender(npz.text("gender"));
    if (m.gender.empty()) m.gender = "neutral";
  }
  return m;
}

void saveAmass(const Motion& motion, const std::string& path, bool compressed) {
  checkFrames(motion, "saveAmass(" + path + ")");
  RowMatrixXd poses = mapPoses(motion.poses, motion.skeleton, smplhSkeleton(), "saveAmass(" + path + ")");
  NpzArchive a;
  a["poses"] = NpyArray::fromMatrix(poses);
  a["trans"] = NpyArray::fromMatrix(motion.trans);
  Eigen::VectorXd betas = motion.betas.size() > 0 ? motion.betas : Eigen::VectorXd::Zero(16);
  a["betas"] = NpyArray::fromDoubles(std::vector<double>(betas.data(), betas.data() + betas.size()),
                                     {int64_t(betas.size())});
  if (motion.dmpls.size() > 0) a["dmpls"] = NpyArray::fromMatrix(motion.dmpls);
  a["mocap_framerate"] = NpyArray::fromDoubles({motion.fps}, {});
  a["gender"] = NpyArray::fromString(motion.gender, true);
  writeNpz(path, a, compressed);
}

Motion resample(const Motion& motion, double targetFps) {
  if (!std::isfinite(targetFps) || targetFps <= 0)
    throw InputError("resample", "target frame rate " + std::to_string(targetFps) + " must be positive");
  if (motion.numFrames() < 1) throw InputError("resample", "motion '" + motion.name + "' has no frames");
  checkFrames(motion, "resample(" + motion.name + ")");
  const int N = motion.numFrames(), J = motion.numJoints();
  const double duration = (N - 1) / motion.fps;
  const int M = int(std::llround(duration * targetFps)) + 1;

  Motion out = motion;
  out.fps = targetFps;
  out.poses.resize(M, 3 * J);
  out.trans.resize(M, 3);
  if (motion.dmpls.size() > 0) out.dmpls.resize(M, motion.dmpls.cols());

  std::vector<Eigen::Quaterniond> q(size_t(N) * size_t(J));
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < J; ++j)
      q[size_t(i) * size_t(J) + size_t(j)] = axisAngleToQuaternion(motion.poses.row(i).segment<3>(3 * j).transpose());

  for (int k = 0; k < M; ++k) {
    double s = std::min(double(k) * motion.fps / targetFps, double(N - 1));
    int i0 = std::min(int(std::floor(s)), N - 1);
    int i1 = std::min(i0 + 1, N - 1);
    double t = s - i0;
    if (t < 1e-12) { t = 0; i1 = i0; }
    for (int j = 0; j < J; ++j) {
      const Eigen::Vector3d a0 = motion.poses.row(i0).segment<3>(3 * j).transpose();
      const Eigen::Vector3d a1 = motion.poses.row(i1).segment<3>(3 * j).transpose();
      Eigen::Vector3d aa;
      if (i1 == i0) {
        aa = a0;
      } else {
        Eigen::Quaterniond qi = q[size_t(i0) * size_t(J) + size_t(j)].slerp(t, q[size_t(i1) * size_t(J) + size_t(j)]);
        aa = continuousAxisAngle(qi, (1 - t) * a0 + t * a1);
      }
      out.poses.row(k).segment<3>(3 * j) = aa.transpose();
    }
    out.trans.row(k) = (1 - t) * motion.trans.row(i0) + t * motion.trans.row(i1);
    if (motion.dmpls.size() > 0) out.dmpls.row(k) = (1 - t) * motion.dmpls.row(i0) + t * motion.dmpls.row(i1);
  }
  return out;
}

GlobalMotion extractGlobalMotion(const Motion& motion) {
  checkFrames(motion, "motion '" + motion.name + "'");
  return {motion.poses.leftCols(3), motion.trans};
}

Motion zeroRoot(const Motion& motion, GlobalMotion* removed) {
  GlobalMotion g = extractGlobalMotion(motion);
  Motion out = motion;
  out.poses.leftCols(3).setZero();
  out.trans.setZero();
  if (removed) *removed = std::move(g);
  return out;
}

Motion restoreGlobalMotion(const Motion& motion, const GlobalMotion& global) {
  checkFrames(motion, "motion '" + motion.name + "'");
  const int N = motion.numFrames();
  if (global.root_orient.rows() != N || global.root_orient.cols() != 3 || global.trans.rows() != N ||
      global.trans.cols() != 3)
    throw InputError("restoreGlobalMotion", "global motion has " + std::to_string(global.root_orient.rows()) +
                                                " frames, the motion " + std::to_string(N));
  Motion out = motion;
  out.poses.leftCols(3) = global.root_orient;
  out.trans = global.trans;
  return out;
}

Motion rotateMotion(const Motion& motion, const Eigen::Matrix3d& Q, const Eigen::Vector3d& rootRest) {
  checkFrames(motion, "motion '" + motion.name + "'");
  Motion out = motion;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (int i = 0; i < motion.numFrames(); ++i) {
    Eigen::Vector3d aa = motion.poses.row(i).head<3>().transpose();
    Eigen::Quaterniond q(orthonormalize(Q * axisAngleToMatrix(aa)));
    // Keep the axis-angle of consecutive frames continuous (no flips at pi).
    Eigen::Vector3d rotated = continuousAxisAngle(q, i == 0 ? matrixToAxisAngle(q.toRotationMatrix()) : previous);
    previous = rotated;
    out.poses.row(i).head<3>() = rotated.transpose();
    Eigen::Vector3d t = motion.trans.row(i).transpose();
    out.trans.row(i) = (Q * (rootRest + t) - rootRest).transpose();
  }
  return out;
}

Motion zUpToYUp(const Motion& motion, const Eigen::Vector3d& rootRest) {
  return rotateMotion(motion, Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                      rootRest);
}

Motion yUpToZUp(const Motion& motion, const Eigen::Vector3d& rootRest) {
  return rotateMotion(motion, Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(),
                      rootRest);
}

}  // namespace trj
