// fuzz_npy: parseNpy on the input bytes, every accessor of the array, and the
// serializeNpy round trip (trj::fuzz::npy in entry_points.hpp).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::npy)
