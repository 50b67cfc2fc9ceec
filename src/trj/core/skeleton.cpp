#include "trj/core/skeleton.hpp"

#include "trj/core/error.hpp"

namespace trj {

int Skeleton::find(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return int(i);
  return -1;
}

void validateParents(const std::vector<int>& parents, const std::string& where) {
  if (parents.empty()) throw InputError(where, "kinematic tree has no joints");
  if (parents[0] != -1) throw InputError(where, "joint 0 must be the root (parent -1)");
  for (size_t j = 1; j < parents.size(); ++j)
    if (parents[j] < 0 || parents[j] >= int(j))
      throw InputError(where, "joint " + std::to_string(j) + " has parent " +
                                  std::to_string(parents[j]) +
                                  " (expected a joint before it: trees must be topologically ordered)");
}

}  // namespace trj
