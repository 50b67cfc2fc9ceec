// The built-in kinematic trees: SMPL's 24 joints, and SMPL-H's, which adds 30
// finger joints (52 in all). BVH files and animals bring their own (the
// Skeleton type is in core/skeleton.hpp).
#pragma once

#include "trj/core/skeleton.hpp"

namespace trj {

/// SMPL's 24-joint tree (docs/method.md section 7): pelvis, left_hip, ..., right_hand.
const Skeleton& smplSkeleton();
/// SMPL-H's 52-joint tree: SMPL's joints 0-21, then 15 left-hand and 15 right-hand
/// finger joints (index1..3, middle, pinky, ring, thumb), as AMASS orders them.
const Skeleton& smplhSkeleton();

}  // namespace trj
