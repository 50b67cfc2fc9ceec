// A kinematic tree: joint names and parents. The type every layer shares (BVH
// files and datasets carry one); the built-in SMPL and SMPL-H trees are in
// body/skeleton.hpp.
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

/// Throws InputError(where) unless `parents` is a valid topologically ordered tree.
void validateParents(const std::vector<int>& parents, const std::string& where);

}  // namespace trj
