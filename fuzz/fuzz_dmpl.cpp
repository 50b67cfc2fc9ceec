// fuzz_dmpl: loadDmpl of the input (written as a file) into a fixed 6-vertex model,
// then one pose with the components (trj::fuzz::dmpl in entry_points.hpp). Inputs
// are mutated as archives.
#include "harness.hpp"
#include "npz_mutator.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::dmpl)
TRJ_FUZZ_NPZ_MUTATOR
