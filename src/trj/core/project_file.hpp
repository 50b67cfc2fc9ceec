// Files that ship with trj (configs, joint maps, the general model), found the same
// way everywhere.
#pragma once

#include <string>

namespace trj {

/// `relative` (e.g. "configs/joint_maps/cmu.json") below the working directory when
/// it exists there, else below the source tree trj was built from (that path is
/// returned even when it does not exist, so errors name it).
std::string projectFile(const std::string& relative);

}  // namespace trj
