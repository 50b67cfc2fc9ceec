// fuzz_zip: ZipReader (libzip behind trj's checks) on the input bytes: every member
// listed, checked and read (trj::fuzz::zip in entry_points.hpp). Byte mutations
// only: the records of the archive are what is under test here. libzip itself is
// Debian's compiled library, not instrumented (docs/fuzzing.md).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::zip)
