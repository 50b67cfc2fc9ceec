// `trj retarget`: animate target meshes of any topology with a motion.
//
// Per mesh, into <out>/<mesh name>/:
//   animation.pc2   point cache, the input's vertex order and units, Y up (Blender:
//                   Mesh Cache modifier; its default axes need no change for Y-up data)
//   animation.glb   glTF 2.0: the rest mesh plus one morph target per frame and an
//                   animation that plays them (Y up; metres if the input was)
//   obj/            frame_00000.obj ... (outputs.obj_sequence)
//   preview/        contact_sheet.png and preview.gif (outputs.preview)
//   summary.json    frames, fps, timings, scale, betas, warnings, the resolved config
// The global motion is applied in the training bodies' frame (the target is
// normalised to their height), so the source's translation is scaled by the
// target's height over the source body's.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "trj/config/model_config.hpp"
#include "trj/config/retarget_config.hpp"
#include "trj/train/checkpoint.hpp"

namespace trj {

/// The general model shipped with trj: models/general/trj.pt below the working
/// directory, else in the source tree trj was built from (the path is returned
/// even when neither exists).
std::string shippedGeneralModel();

/// Which checkpoint animates `motion` (a built-in name, "builtin:<name>" or a
/// file). A checkpoint's categories are its training config's data.categories
/// (empty: every category of its dataset, a general model). The choice: among the
/// candidates trained on the motion's built-in category, the one with the fewest
/// categories; otherwise (a file, or a category none was trained on) the first
/// general one; otherwise the first candidate, with a warning in `reason`.
/// Throws InputError for an empty list or an unreadable checkpoint.
struct CheckpointChoice {
  std::string path;
  std::string reason;     ///< one line: why this one
  bool warning = false;   ///< the motion lies outside what the chosen model was trained on
  LoadedCheckpoint checkpoint;  ///< the chosen one, as read to choose it
};
CheckpointChoice chooseCheckpoint(const std::vector<std::string>& candidates, const std::string& motion);

/// Peak memory (bytes) of retargeting one mesh of `faces` triangles with a model of
/// these sizes, beside the process's own (LibTorch, the model): per face the
/// operators, factorisation, WKS eigenpairs, features and a window's Jacobians
/// (about 14 kB) plus the per-face first-layer parts and inference chunks (about 41
/// bytes per unit of the widest hidden layer). Fitted to peak RSS measured on this
/// machine: 2,032 / 8,128 / 18,288 faces at width 256 gave 369 / 507 / 760 MB, and
/// 13,776 faces at the release's 512, 805 MB; the 320 MB the process itself takes
/// is included.
double retargetMemoryEstimate(int64_t faces, const ModelConfig& model);

/// Runs the whole retarget and returns one summary per mesh. Throws InputError for
/// unreadable inputs (checkpoint, motion, meshes: the first bad mesh stops the run
/// before any output is written for it), RuntimeFailure for failures while solving
/// or writing. Outputs are written atomically. With config.jobs > 1, that many meshes
/// are retargeted at once, each on threads / jobs threads; the first error lets the
/// meshes already under way finish, starts no other, and is then thrown.
/// A mesh's folder that holds anything is replaced only with `overwrite`, else
/// OutputExists (exit 1) names it before any work; each folder is replaced whole,
/// when its mesh is done. A mesh whose retargetMemoryEstimate (times the meshes
/// running at once) exceeds the memory available is refused with RuntimeFailure
/// naming it and the estimate, before its operators are built.
std::vector<nlohmann::json> retarget(const RetargetConfig& config, bool progress = true, bool overwrite = false);

}  // namespace trj
