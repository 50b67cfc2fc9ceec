// Kinematic trees: joint names and parents. The SMPL 24-joint tree is built in;
// SMPL-H adds 30 finger joints (52 in all); BVH files and animals bring their own.
#pragma once

#include <string>
#include <vector>

namespace trj {

/// A kinematic tree. parents[j] < j for every joint but the root (parents[0] = -1):
/// joints are topologically ordered, as in SMPL and as BVH files are read.
struct Skeleton {
  std::vector<std::string> names;  ///< one per joint, unique
  std::vector<int> parents;        ///< -1 for the root
  int numJoints() const { return int(parents.size()); }
  /// Index of the joint called `name`, or -1.
  int find(const std::string& name) const;
};

/// SMPL's 24-joint tree (docs/method.md section 7): pelvis, left_hip, ..., right_hand.
const Skeleton& smplSkeleton();
/// SMPL-H's 52-joint tree: SMPL's joints 0-21, then 15 left-hand and 15 right-hand
/// finger joints (index1..3, middle, pinky, ring, thumb), as AMASS orders them.
const Skeleton& smplhSkeleton();

/// Throws InputError(where) unless `parents` is a valid topologically ordered tree.
void validateParents(const std::vector<int>& parents, const std::string& where);

}  // namespace trj
