// fuzz_npz: parseNpz on the input bytes (the zip layer, then each .npy entry) and
// the writeNpz/readNpz round trip (trj::fuzz::npz in entry_points.hpp). Inputs are
// mutated as archives (npz_mutator.hpp) and, one in eight, as bytes.
#include "harness.hpp"
#include "npz_mutator.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::npz)
TRJ_FUZZ_NPZ_MUTATOR
