// fuzz_config: the JSON configs (train, model, eval, retarget, make-dataset,
// experiment, study). Input: the kind on the first line, optional "set key=value"
// lines (the CLI's --set), then the JSON; parsed, and the resolved config read back
// (trj::fuzz::config in entry_points.hpp). This harness links eval/experiment.cpp and
// eval/study.cpp for the experiment and study configs (TRJ_FUZZ_EVAL_CONFIGS).
#include "harness.hpp"

TRJ_FUZZ_HARNESS(trj::fuzz::config)
