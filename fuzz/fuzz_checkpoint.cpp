// fuzz_checkpoint: loadCheckpoint (a LibTorch archive: the model, an optimizer, the
// JSON meta record with the resolved train config) on the input written as a file
// (trj::fuzz::checkpoint in checkpoint_entry.hpp). Inputs are mutated as zip
// archives, member by member (npz_mutator.hpp), and one in eight as bytes.
#include "checkpoint_entry.hpp"
#include "harness.hpp"
#include "npz_mutator.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::checkpoint)
TRJ_FUZZ_NPZ_MUTATOR
