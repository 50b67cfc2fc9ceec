// Shipping a trained model: a checkpoint's parameters and meta (config, pose size,
// skeleton, training statistics) without the optimizer state, the training
// cursors' tensors and the random-number state, about a third of a training
// checkpoint's size. The result loads everywhere a checkpoint does for inference
// (trj retarget, trj eval) and as a warm start (train.init_from); it cannot resume
// a training run. No LibTorch in this header, so the CLI can call it.
#pragma once

#include <cstdint>
#include <string>

namespace trj {

struct ExportedModel {
  std::string path;
  int64_t parameters = 0;  ///< scalar parameters in the model
  int64_t bytes = 0;       ///< size of the written file
};

/// Reads the checkpoint `in` and writes the slim model to `out` atomically
/// (meta gains "exported_from": `in`). Refuses to overwrite an existing `out`
/// unless `overwrite`. Throws InputError for an unreadable checkpoint or an
/// existing output, RuntimeFailure when writing fails.
ExportedModel exportModel(const std::string& in, const std::string& out, bool overwrite = false);

}  // namespace trj
