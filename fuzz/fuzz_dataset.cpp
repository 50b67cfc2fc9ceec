// fuzz_dataset: openDataset on a folder whose manifest.json is the input, beside two
// small sequence files, then loadSequence of what it lists (trj::fuzz::dataset in
// entry_points.hpp).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::dataset)
