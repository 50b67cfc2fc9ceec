// Dense matrix types shared by every layer.
#pragma once

#include <Eigen/Core>

namespace trj {

/// Row-major dynamic matrix of doubles: one row per frame (poses, translations)
/// or per point, as .npy files and BVH frame lines store them.
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace trj
