#include "trj/body/bvh_to_smpl.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "trj/body/rotation.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/project_file.hpp"
#include "trj/core/error.hpp"

namespace trj {

std::string defaultJointMapPath() { return projectFile("configs/joint_maps/cmu.json"); }

namespace {

size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

/// " (did you mean 'x'?)" for the closest candidate within a few edits, else "".
std::string hint(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  size_t bestD = std::max<size_t>(2, word.size() / 3) + 1;
  for (const std::string& c : candidates) {
    size_t d = editDistance(word, c);
    if (d < bestD) {
      bestD = d;
      best = c;
    }
  }
  return best.empty() ? "" : " (did you mean '" + best + "'?)";
}

std::string entryWhere(const std::string& source, const std::string& key) {
  return (source.empty() ? std::string("joint map") : source) + ": entry '" + key + "'";
}

// Turns the file's up axis into +Y: identity for Y up, a -90 degree turn about X
// for Z up ((x, y, z) -> (x, z, -y)).
Eigen::Matrix3d upToY(char up) {
  if (up == 'z') return Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return Eigen::Matrix3d::Identity();
}

bool isBvhDescendant(const Bvh& clip, int j, int ancestor) {
  for (int p = clip.joints[size_t(j)].parent; p >= 0; p = clip.joints[size_t(p)].parent)
    if (p == ancestor) return true;
  return false;
}

int bvhLowestCommonAncestor(const Bvh& clip, int a, int b) {
  auto depth = [&](int j) {
    int d = 0;
    for (int p = clip.joints[size_t(j)].parent; p >= 0; p = clip.joints[size_t(p)].parent) ++d;
    return d;
  };
  int da = depth(a), db = depth(b);
  while (da > db) a = clip.joints[size_t(a)].parent, --da;
  while (db > da) b = clip.joints[size_t(b)].parent, --db;
  while (a != b) a = clip.joints[size_t(a)].parent, b = clip.joints[size_t(b)].parent;
  return a;
}

int nearestMappedAncestor(const Skeleton& target, const std::vector<int>& bvhJoint, int t) {
  for (int p = target.parents[size_t(t)]; p >= 0; p = target.parents[size_t(p)])
    if (bvhJoint[size_t(p)] >= 0) return p;
  return -1;
}

// The rotation taking unit vectors d_k onto b_k: the smallest one for a single pair
// (or pairs all on one line), the least-squares fit (Kabsch) otherwise.
Eigen::Matrix3d alignRotation(const std::vector<Eigen::Vector3d>& d, const std::vector<Eigen::Vector3d>& b) {
  if (d.size() > 1) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < d.size(); ++k) H += b[k] * d[k].transpose();
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Vector3d s = svd.singularValues();
    if (s[1] > 1e-6 * s[0]) {
      Eigen::Matrix3d Us = svd.matrixU(), V = svd.matrixV();
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      D(2, 2) = (Us * V.transpose()).determinant() < 0 ? -1.0 : 1.0;
      return Us * D * V.transpose();
    }
  }
  return Eigen::Quaterniond::FromTwoVectors(d[0], b[0]).toRotationMatrix();
}

}  // namespace

JointMap parseJointMap(const std::string& text, const std::string& where) {
  nlohmann::ordered_json doc;
  try {
    doc = nlohmann::ordered_json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where, std::string("invalid JSON: ") + e.what());
  }
  if (!doc.is_object()) throw InputError(where, "a joint map must be a JSON object");
  static const std::vector<std::string> keys = {"description", "scale", "up", "joints"};
  JointMap map;
  map.source = where;
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end())
      throw InputError(entryWhere(where, it.key()), "unknown key" + hint(it.key(), keys) +
                                                        "; expected description, scale, up, joints");
  if (!doc.contains("scale")) throw InputError(entryWhere(where, "scale"), "missing (metres per BVH unit)");
  const auto& scale = doc["scale"];
  if (!scale.is_number() || !std::isfinite(scale.get<double>()) || scale.get<double>() <= 0)
    throw InputError(entryWhere(where, "scale"), "must be a positive number (metres per BVH unit)");
  map.scale = scale.get<double>();
  if (doc.contains("up")) {
    const auto& up = doc["up"];
    std::string u = up.is_string() ? up.get<std::string>() : "";
    if (u == "y" || u == "Y")
      map.up = 'y';
    else if (u == "z" || u == "Z")
      map.up = 'z';
    else
      throw InputError(entryWhere(where, "up"), "must be \"y\" or \"z\"");
  }
  if (doc.contains("description") && !doc["description"].is_string())
    throw InputError(entryWhere(where, "description"), "must be a string");
  if (!doc.contains("joints") || !doc["joints"].is_object())
    throw InputError(entryWhere(where, "joints"), "missing or not an object of target joint -> BVH joint names");
  for (auto it = doc["joints"].begin(); it != doc["joints"].end(); ++it) {
    const std::string key = "joints." + it.key();
    const auto& v = it.value();
    JointMap::Entry e;
    e.target = it.key();
    if (v.is_null()) continue;
    if (v.is_string()) {
      e.bvh.push_back(v.get<std::string>());
    } else if (v.is_array() && !v.empty()) {
      for (const auto& s : v) {
        if (!s.is_string()) throw InputError(entryWhere(where, key), "list entries must be BVH joint names (strings)");
        e.bvh.push_back(s.get<std::string>());
      }
    } else {
      throw InputError(entryWhere(where, key), "must be a BVH joint name, a non-empty list of names, or null");
    }
    for (const std::string& s : e.bvh)
      if (s.empty()) throw InputError(entryWhere(where, key), "empty BVH joint name");
    map.joints.push_back(e);
  }
  return map;
}

JointMap loadJointMap(const std::string& path) { return parseJointMap(readFile(path), path); }

ResolvedJointMap resolveJointMap(const Bvh& clip, const JointMap& map, const Skeleton& target) {
  const int J = target.numJoints();
  validateParents(target.parents, "target skeleton");
  if (target.names.size() != target.parents.size())
    throw InputError("target skeleton", "has " + std::to_string(target.names.size()) + " names for " +
                                            std::to_string(J) + " joints");
  ResolvedJointMap r;
  r.bvhJoint.assign(size_t(J), -1);
  std::vector<int> owner(size_t(clip.numJoints()), -1);
  std::vector<std::string> bvhNames;
  for (const BvhJoint& b : clip.joints) bvhNames.push_back(b.name);
  const std::string clipName = clip.source.empty() ? std::string("the clip") : clip.source;
  for (const JointMap::Entry& e : map.joints) {
    const std::string where = entryWhere(map.source, "joints." + e.target);
    int t = target.find(e.target);
    if (t < 0) throw InputError(where, "'" + e.target + "' is not a joint of the target skeleton" + hint(e.target, target.names));
    if (r.bvhJoint[size_t(t)] >= 0) throw InputError(where, "'" + e.target + "' is mapped twice");
    int b = -1;
    for (const std::string& name : e.bvh)
      if ((b = clip.find(name)) >= 0) break;
    if (b < 0) {
      if (e.bvh.size() == 1)
        throw InputError(where, "'" + e.bvh[0] + "' is not a joint of " + clipName + hint(e.bvh[0], bvhNames));
      std::string list;
      for (const std::string& name : e.bvh) list += (list.empty() ? "'" : ", '") + name + "'";
      throw InputError(where, "none of " + list + " is a joint of " + clipName);
    }
    if (owner[size_t(b)] >= 0)
      throw InputError(where, "BVH joint '" + clip.joints[size_t(b)].name + "' is already mapped to '" +
                                  target.names[size_t(owner[size_t(b)])] + "'");
    owner[size_t(b)] = t;
    r.bvhJoint[size_t(t)] = b;
  }
  if (J == 0 || r.bvhJoint[0] < 0)
    throw InputError(entryWhere(map.source, "joints"),
                     "the target's root '" + (J ? target.names[0] : std::string("?")) + "' must be mapped");
  for (int t = 1; t < J; ++t) {
    if (r.bvhJoint[size_t(t)] < 0) continue;
    int a = nearestMappedAncestor(target, r.bvhJoint, t);
    if (a >= 0 && !isBvhDescendant(clip, r.bvhJoint[size_t(t)], r.bvhJoint[size_t(a)]))
      throw InputError(entryWhere(map.source, "joints." + target.names[size_t(t)]),
                       "BVH joint '" + clip.joints[size_t(r.bvhJoint[size_t(t)])].name + "' is not below '" +
                           clip.joints[size_t(r.bvhJoint[size_t(a)])].name + "' (the joint mapped to '" +
                           target.names[size_t(a)] + "') in " + clipName);
  }
  return r;
}

Motion bvhToSmpl(const Bvh& clip, const JointMap& map, const Skeleton& target, const RowMatrixXd& rest,
                 const BvhToSmplOptions& options) {
  const int J = target.numJoints();
  const std::string clipName = clip.source.empty() ? std::string("BVH clip") : clip.source;
  if (rest.rows() != J || rest.cols() != 3)
    throw InputError("target rest joints", "expected " + std::to_string(J) + " x 3, got " +
                                               std::to_string(rest.rows()) + " x " + std::to_string(rest.cols()));
  if (!rest.allFinite()) throw InputError("target rest joints", "contain NaN or infinite values");
  if (!std::isfinite(options.targetFps) || options.targetFps < 0)
    throw InputError("option targetFps", "must be 0 (keep the clip's rate) or a positive frame rate");
  if (clip.numFrames() == 0) throw InputError(clipName, "the clip has no frames");
  const ResolvedJointMap res = resolveJointMap(clip, map, target);
  const std::vector<int>& bj = res.bvhJoint;
  const Eigen::Matrix3d U = upToY(map.up);

  // Rest poses, both in metres with Y up.
  const BvhPose bvhRest = bvhRestPose(clip);
  RowMatrixXd P0 = (bvhRest.positions * U.transpose()) * map.scale;
  double extent = 1e-300;
  for (Eigen::Index j = 0; j < P0.rows(); ++j) extent = std::max(extent, (P0.row(j) - P0.row(0)).norm());
  for (int j = 0; j < J; ++j) extent = std::max(extent, (rest.row(j) - rest.row(0)).norm());
  const double tiny = 1e-6 * extent;

  std::vector<std::vector<int>> kids(static_cast<size_t>(J));
  for (int t = 1; t < J; ++t)
    if (bj[size_t(t)] >= 0) {
      int a = nearestMappedAncestor(target, bj, t);
      if (a >= 0) kids[size_t(a)].push_back(t);
    }

  std::vector<Eigen::Matrix3d> C(size_t(J), Eigen::Matrix3d::Identity());
  std::vector<int> src(size_t(J), -1);
  for (int t = 0; t < J; ++t) {
    if (bj[size_t(t)] < 0) continue;
    std::vector<Eigen::Vector3d> d, b;
    int s = -1;
    for (int k : kids[size_t(t)]) {
      int parentOfChild = clip.joints[size_t(bj[size_t(k)])].parent;
      s = s < 0 ? parentOfChild : bvhLowestCommonAncestor(clip, s, parentOfChild);
      Eigen::Vector3d dk = (rest.row(k) - rest.row(t)).transpose();
      Eigen::Vector3d bk = (P0.row(bj[size_t(k)]) - P0.row(bj[size_t(t)])).transpose();
      if (dk.norm() > tiny && bk.norm() > tiny) {
        d.push_back(dk.normalized());
        b.push_back(bk.normalized());
      }
    }
    src[size_t(t)] = s < 0 ? bj[size_t(t)] : s;
    if (!d.empty()) {
      C[size_t(t)] = alignRotation(d, b);
    } else {
      int a = nearestMappedAncestor(target, bj, t);
      if (a >= 0) C[size_t(t)] = C[size_t(a)];
    }
  }

  // Leg-length ratio: the length of the mapped chain from the root to the target's
  // lowest mapped joint (at rest), in the target over the same chain in the clip.
  // Lengths, not heights: a rest pose with the legs apart (CMU's) is shorter than
  // its legs are long.
  double ratio = 1.0;
  if (options.scaleTranslationToTarget) {
    int lowest = 0;
    for (int t = 0; t < J; ++t)
      if (bj[size_t(t)] >= 0 && rest(t, 1) < rest(lowest, 1)) lowest = t;
    double lenT = 0, lenB = 0;
    for (int t = lowest, a; (a = nearestMappedAncestor(target, bj, t)) >= 0; t = a) {
      lenT += (rest.row(t) - rest.row(a)).norm();
      lenB += (P0.row(bj[size_t(t)]) - P0.row(bj[size_t(a)])).norm();
    }
    if (lenT > tiny && lenB > tiny) ratio = lenT / lenB;
  }

  const int N = clip.numFrames();
  std::vector<Eigen::Quaterniond> local(size_t(N) * size_t(J));
  RowMatrixXd trans(N, 3);
  std::vector<Eigen::Matrix3d> A(static_cast<size_t>(J));
  for (int f = 0; f < N; ++f) {
    const BvhPose pose = bvhForwardKinematics(clip, f);
    for (int t = 0; t < J; ++t) {
      int p = target.parents[size_t(t)];
      if (bj[size_t(t)] >= 0)
        A[size_t(t)] = U * pose.rotations[size_t(src[size_t(t)])] * U.transpose() * C[size_t(t)];
      else
        A[size_t(t)] = A[size_t(p)];  // the root is always mapped
      Eigen::Matrix3d R = p < 0 ? A[size_t(t)] : Eigen::Matrix3d(A[size_t(p)].transpose() * A[size_t(t)]);
      local[size_t(f) * size_t(J) + size_t(t)] = Eigen::Quaterniond(orthonormalize(R)).normalized();
    }
    Eigen::Vector3d root = ratio * map.scale * (U * pose.positions.row(bj[0]).transpose());
    trans.row(f) = root.transpose() - rest.row(0);
  }

  Motion m;
  m.skeleton = target;
  m.name = clip.source;
  m.fps = clip.fps();
  std::vector<double> times;  // source frame coordinate of each output frame
  const bool resample = options.targetFps > 0 && std::abs(options.targetFps - clip.fps()) > 1e-9 * clip.fps();
  if (resample) {
    const double duration = (N - 1) * clip.frameTime;
    const long long M = (long long)std::floor(duration * options.targetFps + 1e-9) + 1;
    for (long long k = 0; k < M; ++k) times.push_back(std::min(double(N - 1), k / options.targetFps / clip.frameTime));
    m.fps = options.targetFps;
  } else {
    for (int f = 0; f < N; ++f) times.push_back(f);
  }
  const Eigen::Index M = Eigen::Index(times.size());
  m.poses.resize(M, 3 * J);
  m.trans.resize(M, 3);
  for (Eigen::Index k = 0; k < M; ++k) {
    int i0 = std::min(int(std::floor(times[size_t(k)])), N - 1);
    int i1 = std::min(i0 + 1, N - 1);
    double w = times[size_t(k)] - i0;
    if (w < 1e-12) w = 0;
    for (int t = 0; t < J; ++t) {
      const Eigen::Quaterniond& q0 = local[size_t(i0) * size_t(J) + size_t(t)];
      Eigen::Quaterniond q = w == 0 ? q0 : q0.slerp(w, local[size_t(i1) * size_t(J) + size_t(t)]);
      m.poses.block<1, 3>(k, 3 * t) = quaternionToAxisAngle(q).transpose();
    }
    m.trans.row(k) = (1 - w) * trans.row(i0) + w * trans.row(i1);
  }
  if (!m.poses.allFinite() || !m.trans.allFinite())
    throw RuntimeFailure(clipName + ": converting to joint angles produced non-finite values");
  return m;
}

}  // namespace trj
