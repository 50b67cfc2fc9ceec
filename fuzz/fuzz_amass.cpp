// fuzz_amass: loadAmass (SMPL-H or SMPL-X .npz) on the input written as a file, then
// zUpToYUp (trj::fuzz::amass in entry_points.hpp). Inputs are mutated as archives.
#include "harness.hpp"
#include "npz_mutator.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::amass)
TRJ_FUZZ_NPZ_MUTATOR
