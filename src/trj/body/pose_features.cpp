#include "trj/body/pose_features.hpp"

#include "trj/body/rotation.hpp"
#include "trj/core/error.hpp"

namespace trj {

RowMatrixXd poseFeatures(const RowMatrixXd& poses, const std::string& rep) {
  if (rep != "euler" && rep != "axis_angle" && rep != "rotation_6d")
    throw InputError("pose representation '" + rep + "' is not euler, axis_angle or rotation_6d");
  const int J = int(poses.cols() / 3);
  const int width = rep == "rotation_6d" ? 6 : 3;
  RowMatrixXd out(poses.rows(), width * (J - 1));
  for (Eigen::Index t = 0; t < poses.rows(); ++t)
    for (int j = 1; j < J; ++j) {
      Eigen::Vector3d aa = poses.row(t).segment<3>(3 * j).transpose();
      if (rep == "rotation_6d") {
        // The first two columns of R - I: continuous in the rotation, zero at rest.
        const Eigen::Matrix3d D = axisAngleToMatrix(aa) - Eigen::Matrix3d::Identity();
        out.row(t).segment<3>(6 * (j - 1)) = D.col(0).transpose();
        out.row(t).segment<3>(6 * (j - 1) + 3) = D.col(1).transpose();
      } else {
        out.row(t).segment<3>(3 * (j - 1)) =
            (rep == "euler" ? matrixToEuler(axisAngleToMatrix(aa), "XYZ") : aa).transpose();
      }
    }
  return out;
}

}  // namespace trj
