// A motion: per-frame joint angles of a kinematic tree plus the root's path.
// This is the in-memory form of an AMASS .npz, a converted BVH clip or a built-in
// procedural motion.
#pragma once

#include <Eigen/Core>
#include <string>

#include "trj/core/matrix.hpp"
#include "trj/core/skeleton.hpp"

namespace trj {

struct Motion {
  Skeleton skeleton;     ///< the tree the angles refer to (SMPL-H's 52 joints for AMASS)
  RowMatrixXd poses;     ///< N x 3J axis-angle (radians) of each joint relative to its
                         ///< parent; columns 0:3 are the root's global orientation
  RowMatrixXd trans;     ///< N x 3 root translation, metres, in the frame the root orientation
                         ///< maps into (AMASS: Z up; built-in and BVH-converted motions: Y up)
  Eigen::VectorXd betas; ///< body-shape coefficients of the subject (may be empty)
  RowMatrixXd dmpls;     ///< N x 8 soft-tissue coefficients, or 0 x 0
  double fps = 30.0;     ///< frames per second
  std::string gender = "neutral";
  std::string category;  ///< "walk", "run", ... (empty when unknown)
  std::string name;      ///< where it came from (file name or procedural name)

  int numFrames() const { return int(poses.rows()); }
  int numJoints() const { return skeleton.numJoints(); }
};

}  // namespace trj
