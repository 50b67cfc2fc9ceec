#include "trj/body/pose_features.hpp"

#include <vector>

#include "trj/body/rotation.hpp"
#include "trj/core/error.hpp"

namespace trj {

RowMatrixXd poseFeatures(const RowMatrixXd& poses, const std::string& rep, const std::vector<int>& parents) {
  const bool known = rep == "euler" || rep == "axis_angle" || rep == "rotation_6d" || rep == "global_rotation_6d";
  if (!known)
    throw InputError("pose representation '" + rep + "' is not euler, axis_angle, rotation_6d or global_rotation_6d");
  const int J = int(poses.cols() / 3);
  if (int(parents.size()) != J)
    throw InputError("pose has " + std::to_string(J) + " joints, its skeleton " + std::to_string(parents.size()));
  const bool sixD = rep == "rotation_6d" || rep == "global_rotation_6d";
  const bool global = rep == "global_rotation_6d";
  const int width = sixD ? 6 : 3;
  RowMatrixXd out(poses.rows(), width * (J - 1));
  std::vector<Eigen::Matrix3d> G(size_t(J), Eigen::Matrix3d::Identity());  // relative to the root
  for (Eigen::Index t = 0; t < poses.rows(); ++t)
    for (int j = 1; j < J; ++j) {
      const Eigen::Vector3d aa = poses.row(t).segment<3>(3 * j).transpose();
      if (!sixD) {
        out.row(t).segment<3>(3 * (j - 1)) =
            (rep == "euler" ? matrixToEuler(axisAngleToMatrix(aa), "XYZ") : aa).transpose();
        continue;
      }
      Eigen::Matrix3d R = axisAngleToMatrix(aa);
      if (global) R = G[size_t(j)] = G[size_t(parents[size_t(j)])] * R;  // G[0] stays I
      // The first two columns of R - I: continuous in the rotation, zero at rest.
      const Eigen::Matrix3d D = R - Eigen::Matrix3d::Identity();
      out.row(t).segment<3>(6 * (j - 1)) = D.col(0).transpose();
      out.row(t).segment<3>(6 * (j - 1) + 3) = D.col(1).transpose();
    }
  return out;
}

}  // namespace trj
