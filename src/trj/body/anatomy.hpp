// Anatomical joint rotations on the SMPL 24-joint tree, in SMPL's rest frame (Y up,
// the character faces +Z, its left is +X; the rest pose is the T-pose). Shared by
// the procedural motions (procedural_motion.cpp) and the pose-coverage generator
// (pose_coverage.cpp), so that "flex", "abduct" and "twist" mean the same in both.
// Angles are radians.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>

namespace trj::anatomy {

/// SMPL joint indices.
enum Joint {
  pelvis = 0, l_hip, r_hip, spine1, l_knee, r_knee, spine2, l_ankle, r_ankle, spine3, l_foot,
  r_foot, neck, l_collar, r_collar, head, l_shoulder, r_shoulder, l_elbow, r_elbow, l_wrist,
  r_wrist, l_hand, r_hand
};
constexpr int kJoints = 24;

/// A side's joints: sg = +1 for the left (at +X), -1 for the right.
struct Side {
  double sg;
  int hip, knee, ankle, foot, collar, shoulder, elbow, wrist, hand;
};
inline const Side kLeft{+1, l_hip, l_knee, l_ankle, l_foot, l_collar, l_shoulder, l_elbow, l_wrist, l_hand};
inline const Side kRight{-1, r_hip, r_knee, r_ankle, r_foot, r_collar, r_shoulder, r_elbow, r_wrist, r_hand};

inline Eigen::Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
inline Eigen::Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
inline Eigen::Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// Positive `flex` moves the thigh forward (+Z), `abd` away from the midline, `twist`
/// turns it about itself (toes outward for positive).
inline Eigen::Matrix3d hipRot(const Side& s, double flex, double abd, double twist = 0) {
  return Rx(-flex) * Rz(s.sg * abd) * Ry(s.sg * twist);
}
/// The shin swings back only (flex >= 0).
inline Eigen::Matrix3d kneeRot(double flex) { return Rx(std::max(0.0, flex)); }
/// `plantar` > 0 points the toes down; `roll` tilts the sole outward; `turn` > 0
/// turns the toes outward about the shin.
inline Eigen::Matrix3d ankleRot(const Side& s, double plantar, double roll = 0, double turn = 0) {
  return Rx(plantar) * Rz(-s.sg * roll) * Ry(s.sg * turn);
}
/// The toes: `flex` > 0 curls them down; `turn` > 0 turns them outward.
inline Eigen::Matrix3d toeRot(const Side& s, double flex, double turn = 0) { return Rx(flex) * Ry(s.sg * turn); }
/// `down` lowers the arm from the T-pose towards the side (pi/2: hanging), `fwd`
/// then swings it forward about the left-right axis, `twist` turns it about itself.
inline Eigen::Matrix3d shoulderRot(const Side& s, double down, double fwd, double twist = 0) {
  return Rx(-fwd) * Rz(-s.sg * down) * Rx(s.sg * twist);
}
/// The arm's direction in spherical terms: `elev` raises it from the horizontal
/// (pi/2: straight up, negative: down towards the side), `azim` swings it forward
/// in the horizontal plane (pi/2: pointing forward, beyond: across the chest,
/// negative: behind). The arm gets there by the shortest swing out of the T-pose,
/// after `twist` has turned it about its own axis: so the twist means the same in
/// every direction, and a hanging arm changing its azimuth does not spin.
inline Eigen::Matrix3d shoulderDirRot(const Side& s, double elev, double azim, double twist = 0) {
  const Eigen::Vector3d x(s.sg, 0, 0);
  const Eigen::Vector3d d(s.sg * std::cos(elev) * std::cos(azim), std::sin(elev), std::cos(elev) * std::sin(azim));
  return Eigen::Quaterniond::FromTwoVectors(x, d).toRotationMatrix() * Rx(s.sg * twist);
}
/// The forearm bends forward (flex >= 0) about a hinge that lies along Y, tilted by
/// `axis` about the upper arm (X) towards +Z for positive values: motion capture
/// converted onto SMPL puts the elbow's hinge wherever its skeleton's elbow frame
/// had it (CMU 131_03: 29 degrees off Y). `twist` then turns the forearm about itself.
inline Eigen::Matrix3d elbowRot(const Side& s, double flex, double axis = 0, double twist = 0) {
  return Rx(s.sg * axis) * Ry(-s.sg * std::max(0.0, flex)) * Rx(-s.sg * axis) * Rx(s.sg * twist);
}
/// `flex` > 0 bends the hand down (palm side, from the T-pose's palm-down hand),
/// `dev` forward, `twist` turns the hand about the forearm (pronation and supination
/// happen at the wrist in SMPL's tree).
inline Eigen::Matrix3d wristRot(const Side& s, double flex, double dev = 0, double twist = 0) {
  return Rz(-s.sg * flex) * Ry(-s.sg * dev) * Rx(s.sg * twist);
}
/// `elev` shrugs the shoulder up, `protract` brings it forward, `twist` turns the
/// shoulder girdle about the collar bone.
inline Eigen::Matrix3d collarRot(const Side& s, double elev, double protract, double twist = 0) {
  return Rz(s.sg * elev) * Ry(-s.sg * protract) * Rx(s.sg * twist);
}
/// The hand joint (SMPL's joints 22 and 23, at the knuckles): `flex` > 0 curls the
/// fingers down, `dev` swings them forward. Mocap skeletons often leave a constant
/// few degrees here.
inline Eigen::Matrix3d handRot(const Side& s, double flex, double dev = 0) {
  return Rz(-s.sg * flex) * Ry(-s.sg * dev);
}
/// `lean` > 0 bends forward, `bend` > 0 to the character's left, `twist` > 0 turns the
/// left shoulder back. Also the neck and head (`twist` > 0 turns the face to the left).
inline Eigen::Matrix3d spineRot(double lean, double bend, double twist) { return Rx(lean) * Rz(-bend) * Ry(twist); }

/// Spreads a trunk rotation over the three spine joints (40 / 30 / 30 % of the lean
/// and bend, 30 / 30 / 40 % of the twist). R: 24 local rotations.
template <typename Rotations>
void setSpine(Rotations& R, double lean, double bend, double twist) {
  R[spine1] = spineRot(0.4 * lean, 0.4 * bend, 0.3 * twist);
  R[spine2] = spineRot(0.3 * lean, 0.3 * bend, 0.3 * twist);
  R[spine3] = spineRot(0.3 * lean, 0.3 * bend, 0.4 * twist);
}

}  // namespace trj::anatomy
