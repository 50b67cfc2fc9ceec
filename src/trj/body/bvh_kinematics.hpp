// Forward kinematics of BVH clips (io/bvh.hpp reads and writes them), in the
// conventions io/bvh.hpp states: R_j is the product of the joint's rotation
// channels in file order; W_j = W_parent * R_j, P_j = P_parent + W_parent * t_j.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "trj/core/matrix.hpp"
#include "trj/io/bvh.hpp"

namespace trj {

/// World-space pose of one frame.
struct BvhPose {
  RowMatrixXd positions;                   ///< numJoints x 3 joint positions, file units
  std::vector<Eigen::Matrix3d> rotations;  ///< numJoints world rotations W_j (x_world = W_j x_local)
  RowMatrixXd endSites;                    ///< one row per End Site (joints in order, then file order), file units
  std::vector<int> endSiteJoint;           ///< the joint each endSites row hangs from
};

/// Rotation of joint `j` from its channel values (`values` holds the whole frame
/// row, numChannels entries, degrees). Identity for a joint without rotation channels.
Eigen::Matrix3d bvhJointRotation(const Bvh& clip, int j, const Eigen::Ref<const Eigen::RowVectorXd>& values);

/// Forward kinematics for one row of channel values (numChannels entries).
/// TRJ_ASSERT if the row has the wrong length.
BvhPose bvhForwardKinematics(const Bvh& clip, const Eigen::Ref<const Eigen::RowVectorXd>& values);
/// Forward kinematics of frame `frame` (0 <= frame < numFrames, TRJ_ASSERT otherwise).
BvhPose bvhForwardKinematics(const Bvh& clip, int frame);
/// The rest pose: joints at their OFFSETs, no rotation.
BvhPose bvhRestPose(const Bvh& clip);

/// Letters of joint j's rotation channels in file order, e.g. "ZXY" ("" if none).
std::string bvhRotationOrder(const BvhJoint& joint);

/// Sets joint j's rotation channels in frame `frame` so that bvhJointRotation gives
/// `R` (a rotation matrix). Throws InputError(clip.source) unless the joint has
/// exactly one rotation channel per axis.
void setBvhJointRotation(Bvh& clip, int frame, int j, const Eigen::Matrix3d& R);
/// Sets joint j's position channels in frame `frame` to `t` (file units). Throws
/// InputError(clip.source) unless the joint has all three position channels.
void setBvhJointTranslation(Bvh& clip, int frame, int j, const Eigen::Vector3d& t);

}  // namespace trj
