// fuzz_obj: readObj (trj's line checks, then tinyobjloader, compiled here with the
// same instrumentation) on the input written as a file. Failure: see
// entry_points.hpp; the contract checked is trj::fuzz::obj's.
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::obj)
