// fuzz_pc2: parsePc2 on the input bytes and the serializePc2 round trip
// (trj::fuzz::pc2 in entry_points.hpp).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::pc2)
