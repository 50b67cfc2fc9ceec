#include "trj/body/bvh_kinematics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "trj/body/rotation.hpp"
#include "trj/core/error.hpp"

namespace trj {

Eigen::Matrix3d bvhJointRotation(const Bvh& clip, int j, const Eigen::Ref<const Eigen::RowVectorXd>& values) {
  const BvhJoint& b = clip.joints[size_t(j)];
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (size_t c = 0; c < b.channels.size(); ++c) {
    if (!isRotationChannel(b.channels[c])) continue;
    double a = values[b.firstChannel + Eigen::Index(c)] * (M_PI / 180.0);
    R = R * Eigen::AngleAxisd(a, Eigen::Vector3d::Unit(channelAxis(b.channels[c]))).toRotationMatrix();
  }
  return R;
}

BvhPose bvhForwardKinematics(const Bvh& clip, const Eigen::Ref<const Eigen::RowVectorXd>& values) {
  TRJ_ASSERT(values.size() == clip.numChannels(), "BVH frame row has the wrong number of values");
  const int J = clip.numJoints();
  BvhPose pose;
  pose.positions.resize(J, 3);
  pose.rotations.resize(size_t(J));
  size_t numEnd = 0;
  for (const BvhJoint& b : clip.joints) numEnd += b.endSites.size();
  pose.endSites.resize(Eigen::Index(numEnd), 3);
  pose.endSiteJoint.clear();
  Eigen::Index e = 0;
  for (int j = 0; j < J; ++j) {
    const BvhJoint& b = clip.joints[size_t(j)];
    Eigen::Vector3d t = b.offset;
    for (size_t c = 0; c < b.channels.size(); ++c)
      if (!isRotationChannel(b.channels[c])) t[channelAxis(b.channels[c])] = values[b.firstChannel + Eigen::Index(c)];
    Eigen::Matrix3d R = bvhJointRotation(clip, j, values);
    if (b.parent < 0) {
      pose.rotations[size_t(j)] = R;
      pose.positions.row(j) = t.transpose();
    } else {
      const Eigen::Matrix3d& Wp = pose.rotations[size_t(b.parent)];
      pose.rotations[size_t(j)] = Wp * R;
      pose.positions.row(j) = pose.positions.row(b.parent) + (Wp * t).transpose();
    }
    for (const Eigen::Vector3d& s : b.endSites) {
      pose.endSites.row(e++) = pose.positions.row(j) + (pose.rotations[size_t(j)] * s).transpose();
      pose.endSiteJoint.push_back(j);
    }
  }
  return pose;
}

BvhPose bvhForwardKinematics(const Bvh& clip, int frame) {
  TRJ_ASSERT(frame >= 0 && frame < clip.numFrames(), "BVH frame index out of range");
  return bvhForwardKinematics(clip, clip.frames.row(frame));
}

BvhPose bvhRestPose(const Bvh& clip) {
  Eigen::RowVectorXd values = Eigen::RowVectorXd::Zero(clip.numChannels());
  for (const BvhJoint& b : clip.joints)
    for (size_t c = 0; c < b.channels.size(); ++c)
      if (!isRotationChannel(b.channels[c])) values[b.firstChannel + Eigen::Index(c)] = b.offset[channelAxis(b.channels[c])];
  return bvhForwardKinematics(clip, values);
}

std::string bvhRotationOrder(const BvhJoint& joint) {
  std::string order;
  for (BvhChannel c : joint.channels)
    if (isRotationChannel(c)) order += char('X' + channelAxis(c));
  return order;
}

void setBvhJointRotation(Bvh& clip, int frame, int j, const Eigen::Matrix3d& R) {
  TRJ_ASSERT(j >= 0 && j < clip.numJoints() && frame >= 0 && frame < clip.numFrames(), "BVH index out of range");
  const BvhJoint& b = clip.joints[size_t(j)];
  std::string order = bvhRotationOrder(b);
  std::string sorted = order;
  std::sort(sorted.begin(), sorted.end());
  if (sorted != "XYZ")
    throw InputError(clip.source.empty() ? "BVH clip" : clip.source,
                     "joint '" + b.name + "' has rotation channels '" + order + "'; setting a rotation needs one per axis");
  Eigen::Vector3d a = matrixToEuler(R, order) * (180.0 / M_PI);
  int k = 0;
  for (size_t c = 0; c < b.channels.size(); ++c)
    if (isRotationChannel(b.channels[c])) clip.frames(frame, b.firstChannel + Eigen::Index(c)) = a[k++];
}

void setBvhJointTranslation(Bvh& clip, int frame, int j, const Eigen::Vector3d& t) {
  TRJ_ASSERT(j >= 0 && j < clip.numJoints() && frame >= 0 && frame < clip.numFrames(), "BVH index out of range");
  const BvhJoint& b = clip.joints[size_t(j)];
  int found = 0;
  for (BvhChannel c : b.channels) found += isRotationChannel(c) ? 0 : 1;
  if (found != 3)
    throw InputError(clip.source.empty() ? "BVH clip" : clip.source,
                     "joint '" + b.name + "' does not have all three position channels");
  for (size_t c = 0; c < b.channels.size(); ++c)
    if (!isRotationChannel(b.channels[c])) clip.frames(frame, b.firstChannel + Eigen::Index(c)) = t[channelAxis(b.channels[c])];
}

}  // namespace trj
