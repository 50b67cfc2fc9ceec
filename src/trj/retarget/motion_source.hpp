// Where a retarget's motion comes from: an AMASS .npz, a BVH clip through a
// joint-name map, or a built-in procedural motion by name ("walk" or
// "builtin:walk"). Every source ends up on the skeleton the networks were trained
// on, at their frame rate, Y up.
#pragma once

#include <cstdint>
#include <string>

#include "trj/body/bvh_to_smpl.hpp"  // defaultJointMapPath
#include "trj/body/motion.hpp"

namespace trj {

struct MotionSourceOptions {
  Skeleton skeleton;        ///< the training skeleton (checkpoint meta)
  RowMatrixXd restJoints;   ///< its rest joints, J x 3 metres (for BVH conversion, AMASS axes)
  double fps = 30;          ///< the training frame rate
  std::string jointMap;     ///< BVH joint map JSON; empty: configs/joint_maps/cmu.json
  int frames = 0;           ///< built-in motions: their length (0: 150); files: cut to this (0: all)
  uint64_t seed = 0;        ///< built-in motions: the subject's style
};

/// Loads `spec`. Throws InputError naming the file (or listing the built-in names)
/// when it cannot be read or mapped onto the training skeleton.
Motion loadSourceMotion(const std::string& spec, const MotionSourceOptions& options);

}  // namespace trj
