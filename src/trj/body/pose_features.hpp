// The per-frame pose the networks read (docs/method.md section 4): the joint angles of
// every non-root joint relative to its parent. The root is excluded: networks are
// trained with the root orientation zeroed.
#pragma once

#include <string>

#include "trj/body/motion.hpp"

namespace trj {

/// poses: T x 3J axis-angle (radians) relative to parents, columns 0:3 the root.
/// representation "euler" (the paper: intrinsic XYZ Euler angles, radians),
/// "axis_angle" (the release), or "rotation_6d": the first two columns of R - I
/// (Zhou et al., CVPR 2019: continuous over all rotations, unlike Euler angles,
/// which flip near a middle angle of 90 degrees, an arm swung across the chest, and
/// axis-angle, which flips at 180; zero at rest). Returns T x 3(J - 1), or
/// T x 6(J - 1) for rotation_6d. Throws InputError on an unknown representation.
RowMatrixXd poseFeatures(const RowMatrixXd& poses, const std::string& representation);

}  // namespace trj
