// The per-frame pose the networks read (docs/method.md section 4): the joint angles of
// every non-root joint relative to its parent, or, as an option, each joint's rotation
// relative to the root (the same information, composed down the tree). The root is
// excluded: networks are trained with the root orientation zeroed.
#pragma once

#include <string>
#include <vector>

#include "trj/body/motion.hpp"

namespace trj {

/// poses: T x 3J axis-angle (radians) relative to parents, columns 0:3 the root;
/// parents: the kinematic tree (parents[j] < j, -1 for the root), J entries.
/// representation
/// - "euler": the paper, intrinsic XYZ Euler angles relative to the parent (radians);
/// - "axis_angle": the release, axis-angle relative to the parent;
/// - "rotation_6d": the first two columns of R - I, R relative to the parent (Zhou et
///   al., CVPR 2019: continuous over all rotations, unlike Euler angles, which flip
///   near a middle angle of 90 degrees, an arm swung across the chest, and axis-angle,
///   which flips at 180; zero at rest);
/// - "global_rotation_6d": the same of G_j = G_parent(j) R_j, the joint's rotation
///   relative to the root (G_root = I, the root's own rotation ignored): the rotation
///   a bone's triangles actually turn by, which otherwise the network has to compose
///   from up to six rotations (a forearm: spine1-3, collar, shoulder, elbow). Zero
///   at rest.
/// Returns T x 3(J - 1), or T x 6(J - 1) for the 6D forms. Throws InputError on an
/// unknown representation, or when parents does not have J entries.
RowMatrixXd poseFeatures(const RowMatrixXd& poses, const std::string& representation,
                         const std::vector<int>& parents);

}  // namespace trj
