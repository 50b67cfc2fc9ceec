// Pose coverage (body/pose_coverage.hpp): the joint ranges, the random coverage
// motion, the range sweeps and the identity motion; the rotation_6d pose
// features; datasets driven by coverage, evaluation-only motions and BVH clips.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <set>

#include "support/environment.hpp"
#include "trj/body/anatomy.hpp"
#include "trj/body/pose_coverage.hpp"
#include "trj/body/pose_features.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/rotation.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/data/make_dataset.hpp"
#include "trj/body/bvh_kinematics.hpp"
#include "trj/io/bvh.hpp"
#include "trj/io/dataset.hpp"

namespace fs = std::filesystem;
using namespace trj;

namespace {

constexpr double kDeg = M_PI / 180;

Eigen::Matrix3d rot(const Motion& m, int t, int j) {
  return axisAngleToMatrix(m.poses.row(t).segment<3>(3 * j).transpose());
}

// The left upper arm's direction in the body frame at frame t (spine and collar included).
Eigen::Vector3d leftArm(const Motion& m, int t) {
  const std::vector<int>& parents = smplSkeleton().parents;
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  std::vector<int> chain;
  for (int j = anatomy::l_shoulder; j > 0; j = parents[size_t(j)]) chain.push_back(j);
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) G = G * rot(m, t, *it);
  return G * Eigen::Vector3d::UnitX();
}

// Coverage motions of 192 frames for seeds 0 .. n-1.
std::vector<Motion> coverageDraws(int n) {
  std::vector<Motion> out;
  for (int seed = 0; seed < n; ++seed) {
    CoverageOptions o;
    o.frames = 192;
    o.seed = uint64_t(seed);
    out.push_back(makeCoverageMotion("coverage", o));
  }
  return out;
}

double flexAngle(const Motion& m, int t, int joint) {  // rotation angle of a 1-DOF joint
  return m.poses.row(t).segment<3>(3 * joint).norm();
}

double forearmBend(const Motion& m, int t, int elbow) {  // the angle the forearm leaves the upper arm's line by
  return std::acos(std::clamp((rot(m, t, elbow) * Eigen::Vector3d::UnitX()).x(), -1.0, 1.0));
}

}  // namespace

TEST(JointRanges, EveryRangeHoldsTheRestPoseAndNamesExistingJoints) {
  std::set<std::string> groups;
  for (const JointRange& g : jointRanges()) {
    EXPECT_TRUE(groups.insert(g.name).second) << g.name;
    EXPECT_FALSE(g.dofs.empty()) << g.name;
    for (const std::string& j : g.joints) EXPECT_GE(smplSkeleton().find(j), 0) << j;
    for (const DofRange& d : g.dofs) {
      EXPECT_LT(d.lo, d.hi) << g.name << "." << d.name;
      EXPECT_LE(d.lo, 0) << g.name << "." << d.name;
      EXPECT_GE(d.hi, 0) << g.name << "." << d.name;
      // No joint turns further than half a turn; the shoulder's `forward` is
      // scaled behind the shoulder line (below).
      EXPECT_LE(d.hi - d.lo, g.name == "shoulder" && d.name == "forward" ? 250 : 180) << g.name << "." << d.name;
    }
  }
  EXPECT_EQ(sweepNames().size(), jointRanges().size());
}

TEST(JointRanges, ShoulderSwingsFurtherBehindTheLowerTheArm) {
  EXPECT_EQ(shoulderAzimuth(0.0, 100 * kDeg), 100 * kDeg) << "in front: as given";
  EXPECT_EQ(shoulderAzimuth(-90 * kDeg, 100 * kDeg), 100 * kDeg);
  EXPECT_NEAR(shoulderAzimuth(0.0, -120 * kDeg) / kDeg, -40, 1e-9) << "a level arm: 40 degrees behind at most";
  EXPECT_NEAR(shoulderAzimuth(60 * kDeg, -120 * kDeg) / kDeg, -40, 1e-9) << "a raised arm too";
  EXPECT_NEAR(shoulderAzimuth(-90 * kDeg, -120 * kDeg) / kDeg, -180, 1e-9) << "a hanging arm: any direction";
  // The shortest-swing chart: a hanging arm (85 degrees down) that changes its
  // azimuth by 10 degrees moves by 10 cos(85) = 0.9 degrees and does not spin about
  // itself: under 2 degrees in all (a chart that turned about the vertical first
  // would spin it by 10).
  for (double azim : {-170.0, -90.0, 0.0, 90.0}) {
    Eigen::Matrix3d a = anatomy::shoulderDirRot(anatomy::kLeft, -85 * kDeg, azim * kDeg);
    Eigen::Matrix3d b = anatomy::shoulderDirRot(anatomy::kLeft, -85 * kDeg, (azim + 10) * kDeg);
    EXPECT_LT(Eigen::AngleAxisd(a.transpose() * b).angle() / kDeg, 2.0) << azim;
    EXPECT_NEAR((a * Eigen::Vector3d::UnitX()).y(), -std::sin(85 * kDeg), 1e-12);
  }
}

TEST(JointRanges, ZeroAnglesAreTheRestPose) {
  EXPECT_EQ(anatomicalPose(Eigen::VectorXd::Zero(coverageDofCount())), Eigen::VectorXd::Zero(72));
}

TEST(CoverageMotion, ReproducibleBySeedAndStartsAtRest) {
  CoverageOptions o;
  o.frames = 150;
  o.seed = 3;
  Motion a = makeCoverageMotion("coverage", o), b = makeCoverageMotion("coverage", o);
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.trans, b.trans);
  o.seed = 4;
  EXPECT_NE(makeCoverageMotion("coverage", o).poses, a.poses);
  ASSERT_EQ(a.numFrames(), 150);
  ASSERT_EQ(a.poses.cols(), 72);
  EXPECT_LT(a.poses.row(0).norm(), 1e-12);
  EXPECT_LT(a.trans.row(0).norm(), 1e-9);
  EXPECT_EQ(a.category, "coverage");
  EXPECT_FALSE(a.poses.rightCols(6).isZero()) << "the hands move too";
  for (int t = 0; t < a.numFrames(); ++t)
    for (int j : {anatomy::l_hand, anatomy::r_hand})
      EXPECT_LE(flexAngle(a, t, j) / kDeg, std::hypot(25.0, 20.0) + 1e-6) << "frame " << t;
}

TEST(CoverageMotion, SmoothInTime) {
  // No joint turns by more than 25 degrees between two frames at 30 fps (750 deg/s; a
  // shoulder's full twist in half a second reaches about 600), and the root does
  // not jump: under 15 cm a frame. The vertical placement follows the lowest contact
  // point without inertia, so when the supporting contact changes quickly (a knee
  // swinging below the stance foot) the root moves by up to about 11 cm a frame.
  const std::vector<Motion> draws = coverageDraws(10);
  for (size_t seed = 0; seed < draws.size(); ++seed) {
    const Motion& m = draws[seed];
    for (int t = 1; t < m.numFrames(); ++t) {
      for (int j = 0; j < 24; ++j) {
        Eigen::AngleAxisd d(rot(m, t - 1, j).transpose() * rot(m, t, j));
        ASSERT_LT(d.angle(), 25 * kDeg) << "seed " << seed << " frame " << t << " joint " << j;
      }
      ASSERT_LT((m.trans.row(t) - m.trans.row(t - 1)).norm(), 0.15) << "seed " << seed << " frame " << t;
    }
  }
}

TEST(CoverageMotion, ReachesTheRangesAndStaysInside) {
  // Over 30 draws: arms overhead and across the chest, deep knee and hip flexion,
  // the rest pose; knees and elbows never beyond their limits.
  double armUp = -1, armAcross = -1, knee = 0, elbow = 0, hipFlex = 0, maxKnee = 0;
  int restFrames = 0;
  for (const Motion& m : coverageDraws(30)) {
    for (int t = 0; t < m.numFrames(); ++t) {
      Eigen::Vector3d a = leftArm(m, t);
      armUp = std::max(armUp, a.y());
      armAcross = std::max(armAcross, -a.x());  // pointing to the body's right
      knee = std::max(knee, flexAngle(m, t, anatomy::l_knee));
      maxKnee = std::max(maxKnee, flexAngle(m, t, anatomy::r_knee));
      elbow = std::max(elbow, forearmBend(m, t, anatomy::r_elbow));
      Eigen::Vector3d thigh = rot(m, t, anatomy::l_hip) * Eigen::Vector3d(0, -1, 0);
      hipFlex = std::max(hipFlex, std::atan2(thigh.z(), -thigh.y()));
      restFrames += m.poses.row(t).norm() < 0.05;
    }
  }
  EXPECT_GT(armUp, 0.95) << "an arm straight up";
  EXPECT_GT(armAcross, 0.3) << "an arm across the chest";
  EXPECT_GT(knee / kDeg, 125);
  EXPECT_LE(std::max(knee, maxKnee) / kDeg, 145 + 1e-9);
  EXPECT_GT(elbow / kDeg, 125);
  EXPECT_LE(elbow / kDeg, 145 + 1e-9);
  EXPECT_GT(hipFlex / kDeg, 95);
  EXPECT_GT(restFrames, 30) << "the rest pose and its neighbourhood are visited";
}

TEST(CoverageMotion, KneelsAndSquatsStandOnTheGround) {
  // groundedTranslation lowers the root for deep knee bends and keeps it at 0 at rest.
  RowMatrixXd rest = RowMatrixXd::Zero(1, 72);
  EXPECT_NEAR(groundedTranslation(rest)(0, 1), 0, 1e-12);
  Eigen::VectorXd angles = Eigen::VectorXd::Zero(coverageDofCount());
  // Every hip and knee fully flexed is a squat: the root drops by more than 30 cm.
  int k = 0;
  for (const JointRange& g : jointRanges())
    for (int side = 0; side < (g.sided ? 2 : 1); ++side)
      for (const DofRange& d : g.dofs) {
        if ((g.name == "hip" && d.name == "flex") || g.name == "knee") angles[k] = d.hi * kDeg;
        ++k;
      }
  RowMatrixXd squat = anatomicalPose(angles).transpose();
  EXPECT_LT(groundedTranslation(squat)(0, 1), -0.3);
}

TEST(RangeSweeps, EachMovesOnlyItsJointsFromRestThroughBothLimits) {
  for (const JointRange& g : jointRanges()) {
    Motion m = makeCoverageMotion("sweep_" + g.name);
    EXPECT_EQ(m.category, "sweep_" + g.name);
    EXPECT_LT(m.poses.row(0).norm(), 1e-12) << g.name;
    EXPECT_LT(m.poses.row(m.numFrames() - 1).norm(), 1e-12) << g.name;
    std::set<int> moved;
    for (int t = 0; t < m.numFrames(); ++t)
      for (int j = 0; j < 24; ++j)
        if (m.poses.row(t).segment<3>(3 * j).norm() > 0) moved.insert(j);
    std::set<int> expected;
    for (const std::string& name : g.joints) {
      expected.insert(smplSkeleton().find(name));
      if (g.sided) expected.insert(smplSkeleton().find("right_" + name.substr(5)));
    }
    EXPECT_EQ(moved, expected) << g.name;
  }
  // The knee sweep reaches exactly the knee's limit.
  Motion knee = makeCoverageMotion("sweep_knee");
  double most = 0;
  for (int t = 0; t < knee.numFrames(); ++t) most = std::max(most, flexAngle(knee, t, anatomy::l_knee));
  EXPECT_NEAR(most / kDeg, 145, 1e-6);
  // The elbow's hinge-axis and twist sweeps bend the forearm to mid-range (72.5
  // degrees) while they turn, so that they move it, and ease it back to straight.
  Motion elbow = makeCoverageMotion("sweep_elbow");
  double bent = 0;
  for (int t = 0; t < elbow.numFrames(); ++t) bent = std::max(bent, forearmBend(elbow, t, anatomy::l_elbow));
  EXPECT_NEAR(bent / kDeg, 145, 1e-6);
  const int perDof = elbow.numFrames() / 6, mid = perDof + perDof / 2;  // the hinge-axis sweep's middle
  EXPECT_NEAR(forearmBend(elbow, mid, anatomy::l_elbow) / kDeg, 72.5, 1e-6);
}

TEST(Anatomy, ElbowHingeAxisTiltsAboutTheUpperArm) {
  // elbowRot(flex, axis) is a rotation by flex about Y turned by `axis` about X:
  // the hinge of a mocap skeleton whose elbow frame differs from SMPL's.
  const double flex = 80 * kDeg, axis = -29 * kDeg;
  Eigen::Matrix3d expected = Eigen::AngleAxisd(-flex, Eigen::Vector3d(0, std::cos(axis), std::sin(axis))).toRotationMatrix();
  EXPECT_LT((anatomy::elbowRot(anatomy::kLeft, flex, axis) - expected).norm(), 1e-12);
  Eigen::Matrix3d mirrored = Eigen::AngleAxisd(flex, Eigen::Vector3d(0, std::cos(axis), -std::sin(axis))).toRotationMatrix();
  EXPECT_LT((anatomy::elbowRot(anatomy::kRight, flex, axis) - mirrored).norm(), 1e-12);
  EXPECT_LT((anatomy::elbowRot(anatomy::kLeft, flex) - anatomy::Ry(-flex)).norm(), 1e-15) << "axis 0 is SMPL's hinge";
}

TEST(IdentityMotion, IsTheRestPoseStandingStill) {
  CoverageOptions o;
  o.frames = 40;
  Motion m = makeCoverageMotion("identity", o);
  EXPECT_EQ(m.numFrames(), 40);
  EXPECT_TRUE(m.poses.isZero());
  EXPECT_TRUE(m.trans.isZero(1e-12));
}

TEST(BuiltinMotions, NamesAndErrors) {
  auto names = builtinMotionNames();
  for (const std::string& n : {"walk", "dance", "coverage", "identity", "sweep_shoulder"})
    EXPECT_TRUE(isBuiltinMotion(n)) << n;
  EXPECT_FALSE(isBuiltinMotion("sweep_tail"));
  try {
    makeBuiltinMotion("sweep_tail", 30, 30, 0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sweep_hip"), std::string::npos) << e.what();
  }
  CoverageOptions bad;
  bad.frames = 1;
  EXPECT_THROW(makeCoverageMotion("coverage", bad), InputError);
  bad.frames = 10;
  bad.fps = 0;
  EXPECT_THROW(makeCoverageMotion("identity", bad), InputError);
  // A procedural name goes to the procedural generator with the same options.
  ProceduralMotionOptions po;
  po.frames = 20;
  po.seed = 9;
  EXPECT_EQ(makeBuiltinMotion("hop", 20, 30, 9).poses, makeProceduralMotion("hop", po).poses);
}

TEST(PoseFeatures, Rotation6dIsZeroAtRestContinuousAndRecoversTheRotation) {
  const std::vector<int>& tree = smplSkeleton().parents;
  RowMatrixXd poses = RowMatrixXd::Zero(1, 72);
  EXPECT_TRUE(poseFeatures(poses, "rotation_6d", tree).isZero());
  EXPECT_EQ(poseFeatures(poses, "rotation_6d", tree).cols(), 6 * 23);
  // The left arm swung forward through 90 degrees in the horizontal plane: Euler XYZ
  // features jump there (the middle angle passes 90), rotation_6d does not.
  const int n = 41;
  RowMatrixXd sweep = RowMatrixXd::Zero(n, 72);
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix3d R = anatomy::shoulderDirRot(anatomy::kLeft, 0.0, (70 + i) * kDeg, 0.0);
    sweep.row(i).segment<3>(3 * anatomy::l_shoulder) = matrixToAxisAngle(R).transpose();
  }
  RowMatrixXd six = poseFeatures(sweep, "rotation_6d", tree), euler = poseFeatures(sweep, "euler", tree);
  double maxSix = 0, maxEuler = 0;
  for (int i = 1; i < n; ++i) {
    maxSix = std::max(maxSix, (six.row(i) - six.row(i - 1)).cwiseAbs().maxCoeff());
    maxEuler = std::max(maxEuler, (euler.row(i) - euler.row(i - 1)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(maxSix, 2 * kDeg) << "one degree a step moves rotation_6d by about a degree";
  EXPECT_GT(maxEuler, 90 * kDeg) << "Euler XYZ flips near a middle angle of 90 degrees";
  // R - I's first two columns plus I, with the third from their cross product, give R back.
  const int k = 6 * (anatomy::l_shoulder - 1);
  Eigen::Vector3d c0 = six.row(7).segment<3>(k).transpose() + Eigen::Vector3d::UnitX();
  Eigen::Vector3d c1 = six.row(7).segment<3>(k + 3).transpose() + Eigen::Vector3d::UnitY();
  Eigen::Matrix3d R;
  R << c0, c1, c0.cross(c1);
  EXPECT_LT((R - axisAngleToMatrix(sweep.row(7).segment<3>(3 * anatomy::l_shoulder).transpose())).norm(), 1e-12);
  EXPECT_THROW(poseFeatures(poses, "quaternion", tree), InputError);
  EXPECT_THROW(poseFeatures(poses, "rotation_6d", smplhSkeleton().parents), InputError) << "52 parents, 24 joints";
}

TEST(PoseFeatures, GlobalRotation6dComposesDownTheTreeAndIgnoresTheRoot) {
  const std::vector<int>& tree = smplSkeleton().parents;
  RowMatrixXd poses = RowMatrixXd::Zero(1, 72);
  EXPECT_TRUE(poseFeatures(poses, "global_rotation_6d", tree).isZero());
  // spine1 bent, the left shoulder lowered, the left elbow bent: the elbow's global
  // rotation is spine * spine1 * spine2 * spine3 * collar * shoulder * elbow.
  poses.row(0).segment<3>(0) = Eigen::RowVector3d(0.3, -0.2, 0.9);  // the root: ignored
  poses.row(0).segment<3>(3 * anatomy::spine1) = Eigen::RowVector3d(0.4, 0.0, 0.1);
  poses.row(0).segment<3>(3 * anatomy::l_shoulder) = Eigen::RowVector3d(0.0, 0.0, -1.2);
  poses.row(0).segment<3>(3 * anatomy::l_elbow) = Eigen::RowVector3d(0.0, -2.0, 0.3);
  RowMatrixXd global = poseFeatures(poses, "global_rotation_6d", tree);
  RowMatrixXd local = poseFeatures(poses, "rotation_6d", tree);
  EXPECT_EQ(global.cols(), 6 * 23);
  Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  for (int j = anatomy::l_elbow; j > 0; j = tree[size_t(j)])
    G = axisAngleToMatrix(poses.row(0).segment<3>(3 * j).transpose()) * G;
  const int k = 6 * (anatomy::l_elbow - 1);
  EXPECT_LT((global.row(0).segment<3>(k).transpose() - (G - Eigen::Matrix3d::Identity()).col(0)).norm(), 1e-12);
  EXPECT_LT((global.row(0).segment<3>(k + 3).transpose() - (G - Eigen::Matrix3d::Identity()).col(1)).norm(), 1e-12);
  // The chain's first joint has no parent rotation to compose: both forms agree there,
  // and on joints outside every moved chain (the right knee) both are zero.
  const int s1 = 6 * (anatomy::spine1 - 1), rk = 6 * (anatomy::r_knee - 1);
  EXPECT_LT((global.row(0).segment<6>(s1) - local.row(0).segment<6>(s1)).norm(), 1e-12);
  EXPECT_TRUE(global.row(0).segment<6>(rk).isZero());
  // Below a moved joint, a joint at rest still turns with its parents.
  const int lw = 6 * (anatomy::l_wrist - 1);
  EXPECT_LT((global.row(0).segment<6>(lw) - global.row(0).segment<6>(k)).norm(), 1e-12);
  EXPECT_TRUE(local.row(0).segment<6>(lw).isZero());
}

// ---- datasets ------------------------------------------------------------------

namespace {

// A BVH clip on the SMPL tree with SMPL's joint names, the reference body's rest
// offsets (metres), random smooth rotations; and a joint map naming every joint.
std::string writeSmplClip(const std::string& dir, const std::string& name, int frames, unsigned seed) {
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd& J = proceduralReferenceBody().joints;
  Bvh clip;
  // Depth-first order over the tree.
  std::vector<std::vector<int>> kids(24);
  for (int j = 1; j < 24; ++j) kids[size_t(sk.parents[size_t(j)])].push_back(j);
  std::vector<std::pair<int, int>> todo{{0, -1}};
  std::vector<int> smplOf;
  int channel = 0;
  while (!todo.empty()) {
    auto [j, parent] = todo.back();
    todo.pop_back();
    BvhJoint b;
    b.name = sk.names[size_t(j)];
    b.parent = parent;
    b.offset = j == 0 ? Eigen::Vector3d(J.row(0).transpose()) : Eigen::Vector3d((J.row(j) - J.row(sk.parents[size_t(j)])).transpose());
    if (j == 0) b.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    for (BvhChannel c : {BvhChannel::Zrotation, BvhChannel::Yrotation, BvhChannel::Xrotation}) b.channels.push_back(c);
    b.firstChannel = channel;
    channel += int(b.channels.size());
    if (kids[size_t(j)].empty()) b.endSites.push_back(Eigen::Vector3d(0, 0.05, 0));
    clip.joints.push_back(b);
    smplOf.push_back(j);
    const int me = int(clip.joints.size()) - 1;
    for (auto it = kids[size_t(j)].rbegin(); it != kids[size_t(j)].rend(); ++it) todo.push_back({*it, me});
  }
  clip.frameTime = 1.0 / 60;
  clip.source = name;
  clip.frames = RowMatrixXd::Zero(frames, channel);
  for (int f = 0; f < frames; ++f) {
    for (int j = 0; j < clip.numJoints(); ++j) {
      const double a = 0.4 * std::sin(0.05 * f + seed + j);
      setBvhJointRotation(clip, f, j, anatomy::Rx(a) * anatomy::Rz(0.5 * a));
    }
    setBvhJointTranslation(clip, f, 0, Eigen::Vector3d(J(0, 0), J(0, 1), J(0, 2) + 0.01 * f));
  }
  const std::string path = (fs::path(dir) / name).string();
  writeBvh(path, clip);
  return path;
}

std::string writeIdentityMap(const std::string& dir) {
  nlohmann::json joints = nlohmann::json::object();
  for (const std::string& n : smplSkeleton().names) joints[n] = n;
  const std::string path = (fs::path(dir) / "smpl_map.json").string();
  writeFileAtomic(path, nlohmann::json({{"scale", 1.0}, {"up", "y"}, {"joints", joints}}).dump());
  return path;
}

MakeDatasetConfig smallConfig(const std::string& out) {
  MakeDatasetConfig c;
  c.out = out;
  c.builtin.faces = 500;
  c.builtin.train_subjects = 2;
  c.builtin.test_subjects = 1;
  c.builtin.val_subjects = 1;
  c.builtin.frames = 12;
  c.builtin.soft_tissue.enabled = false;
  return c;
}

}  // namespace

TEST(MakeDatasetCoverage, EvaluationMotionsOnlyOnHeldOutSubjectsAndCountsPerSubject) {
  test::TempDir dir;
  MakeDatasetConfig c = smallConfig((dir.path / "ds").string());
  c.builtin.categories = {"hop", "coverage"};
  c.builtin.coverage_sequences = 3;
  c.builtin.coverage_frames = 20;
  c.builtin.test_categories = {"identity", "sweep_knee"};
  makeDataset(c, false, false);
  Dataset d = openDataset(c.out);
  std::map<std::string, std::map<std::string, int>> count;  // split -> category -> sequences
  for (const auto& s : d.sequences) {
    count[s.split][s.category]++;
    if (s.category == "coverage") EXPECT_EQ(s.frames, 20);
    if (s.category == "hop") EXPECT_EQ(s.frames, 12);
  }
  EXPECT_EQ(count["train"], (std::map<std::string, int>{{"coverage", 6}, {"hop", 2}}));
  EXPECT_EQ(count["test"], (std::map<std::string, int>{{"coverage", 3}, {"hop", 1}, {"identity", 1}, {"sweep_knee", 1}}));
  EXPECT_EQ(count["val"], count["test"]);
  // The identity sequence's ground truth is its rest mesh (no soft tissue here).
  for (int i = 0; i < int(d.sequences.size()); ++i)
    if (d.sequences[size_t(i)].category == "identity") {
      Sequence s = loadSequence(d, i);
      for (int t = 0; t < s.frames(); ++t) EXPECT_LT((s.frame(t) - s.rest.V).cwiseAbs().maxCoeff(), 1e-5);
    }
}

TEST(MakeDatasetCoverage, ValSubjectsDoNotChangeTheOthers) {
  test::TempDir dir;
  MakeDatasetConfig a = smallConfig((dir.path / "a").string()), b = smallConfig((dir.path / "b").string());
  a.builtin.categories = b.builtin.categories = {"jump"};
  b.builtin.val_subjects = 0;
  makeDataset(a, false, false);
  makeDataset(b, false, false);
  Dataset da = openDataset(a.out), db = openDataset(b.out);
  for (int i = 0; i < int(db.sequences.size()); ++i) {
    const auto& info = db.sequences[size_t(i)];
    int j = -1;
    for (int k = 0; k < int(da.sequences.size()); ++k)
      if (da.sequences[size_t(k)].name == info.name) j = k;
    ASSERT_GE(j, 0) << info.name;
    EXPECT_EQ(loadSequence(da, j).vertices, loadSequence(db, i).vertices) << info.name;
  }
}

TEST(MakeDatasetCoverage, BvhClipsDriveTheBodiesByTheirSplit) {
  test::TempDir dir;
  const std::string map = writeIdentityMap(dir.path.string());
  const std::string trainClip = writeSmplClip(dir.path.string(), "practice.bvh", 150, 1);
  const std::string testClip = writeSmplClip(dir.path.string(), "exam.bvh", 90, 2);
  MakeDatasetConfig c = smallConfig((dir.path / "ds").string());
  c.builtin.categories = {};
  c.builtin.fps = 30;
  c.builtin.bvh.train = {trainClip};
  c.builtin.bvh.test = {testClip};
  c.builtin.bvh.joint_map = map;
  c.builtin.bvh.cut_frames = 32;  // 150 frames at 60 fps -> 75 at 30 -> 32 + 32 (+ 11, dropped)
  makeDataset(c, false, false);
  Dataset d = openDataset(c.out);
  std::map<std::string, std::vector<std::string>> bySplit;
  for (const auto& s : d.sequences) {
    bySplit[s.split].push_back(s.category + ":" + std::to_string(s.frames));
  }
  EXPECT_EQ(bySplit["train"], (std::vector<std::string>{"mocap_practice:32", "mocap_practice:32", "mocap_practice:32",
                                                        "mocap_practice:32"}));
  EXPECT_EQ(bySplit["test"], (std::vector<std::string>{"mocap_exam:45"}));
  EXPECT_TRUE(bySplit["val"].empty()) << "evaluation clips are for the test split only";

  // A clip in both lists is refused, naming it.
  c.builtin.bvh.test = {trainClip};
  try {
    makeDataset(c, true, false);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("practice.bvh"), std::string::npos) << e.what();
  }
  // A missing clip fails, unless skip_missing.
  c.builtin.bvh.test = {(dir.path / "absent.bvh").string()};
  EXPECT_THROW(makeDataset(c, true, false), InputError);
  c.builtin.bvh.skip_missing = true;
  makeDataset(c, true, false);
  for (const auto& s : openDataset(c.out).sequences) EXPECT_NE(s.split, "test");
}

TEST(MakeDatasetCoverage, ConfigRejectsUnknownMotionsWithAHint) {
  nlohmann::json j = {{"source", "builtin"}, {"builtin", {{"test_categories", {"sweep_kne"}}}}};
  try {
    parseConfig<MakeDatasetConfig>(j, "ds.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sweep_knee"), std::string::npos) << e.what();
  }
  j["builtin"] = {{"categories", {"hop", "identity"}}, {"test_categories", {"identity"}}};
  try {
    parseConfig<MakeDatasetConfig>(j, "ds.json");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("builtin.test_categories"), std::string::npos) << e.what();
  }
}
