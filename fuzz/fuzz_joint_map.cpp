// fuzz_joint_map: parseJointMap on the input JSON, then resolveJointMap and
// bvhToSmpl of a fixed CMU-named clip onto SMPL (trj::fuzz::jointMap in
// entry_points.hpp).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::jointMap)
