// fuzz_body_model: loadBodyModel (SMPL/SMPL-H .npz layout) on the input written as a
// file, then validateBodyModel and one rest pose through BodyPoser
// (trj::fuzz::bodyModel in entry_points.hpp). Inputs are mutated as archives.
#include "harness.hpp"
#include "npz_mutator.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::bodyModel)
TRJ_FUZZ_NPZ_MUTATOR
