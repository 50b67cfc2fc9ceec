// fuzz_bvh: parseBvh on the input text, the formatBvh/parseBvh round trip and the
// forward kinematics of the rest pose and first frame (trj::fuzz::bvh in
// entry_points.hpp).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::bvh)
