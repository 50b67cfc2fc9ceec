// fuzz_checkpoint_meta: loadCheckpoint of a checkpoint written around the input as
// its meta record (trj::fuzz::checkpointMeta in checkpoint_entry.hpp): trj's reading
// of the stored config and pose size, and of parameters that may not fit the model
// they describe, without LibTorch's deserializer seeing malformed archives.
#include "checkpoint_entry.hpp"
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::checkpointMeta)
