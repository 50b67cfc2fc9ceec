// `trj make-dataset`: writes a dataset (io/dataset.hpp) either from the built-in
// body and procedural motions (a fresh machine's path: nothing downloaded) or from
// an SMPL-H body model and AMASS motion files (the real users' path).
//
// Ground truth: each frame is posed in world space with its root orientation and
// translation (so that soft tissue, when on, reacts to the global motion), then
// mapped back into the canonical frame the networks train in:
//   v_c = R_root^T (v_world - trans - J_root) + J_root.
#pragma once

#include <string>
#include <vector>

#include "trj/config/json_config.hpp"

namespace trj {

struct SoftTissueConfig {
  bool enabled = true;
  double frequency = 4.5;     ///< Hz
  double damping = 0.25;      ///< damping ratio
  double amplitude = 1.0;
  void visit(ConfigVisitor& v);
};

/// Capture-like noise (body/capture_noise.hpp) on the built-in motions of
/// `categories`; not on the evaluation sets of `test_categories`, nor on BVH clips,
/// which are capture already. Zero (the default): none.
struct CaptureNoiseConfig {
  double rotation_deg = 0;    ///< per axis-angle component, joint and frame, degrees (sd)
  double translation_mm = 0;  ///< per root translation component and frame, mm (sd)
  void visit(ConfigVisitor& v);
};

/// Motion-capture clips driving the built-in bodies (BVH through a joint map).
/// A clip listed under `train` is posed on the training subjects only, one under
/// `test` on the held-out subjects only, so an evaluation clip is never trained on
/// (a file in both lists is an error).
struct BvhClipsConfig {
  std::vector<std::string> train;  ///< BVH files or globs for the train split
  std::vector<std::string> test;   ///< BVH files or globs for the test split
  std::string joint_map;           ///< joint-name map JSON; empty: configs/joint_maps/cmu.json
  int cut_frames = 0;              ///< train clips are cut into pieces of this many frames
                                   ///< (after resampling to builtin.fps; 0: whole clips);
                                   ///< test clips stay whole
  std::string category;            ///< category of every clip; empty: "mocap_<file stem>"
  bool skip_missing = false;       ///< a listed file that does not exist is skipped with a
                                   ///< warning instead of failing (optional data such as
                                   ///< ../shared's clip)
  void visit(ConfigVisitor& v);
};

struct BuiltinSourceConfig {
  int faces = 2000;            ///< triangles of the built-in body (snapped: 500 n^2)
  int train_subjects = 6;      ///< body shapes in the train split
  int test_subjects = 2;       ///< held-out body shapes (the test split)
  int val_subjects = 0;        ///< further held-out body shapes (the "val" split), for
                               ///< choosing settings without looking at the test split
  int64_t seed = 1;            ///< subjects' shapes and motion styles
  double beta_stddev = 1.0;    ///< betas ~ N(0, stddev^2), clamped to +-3
  /// Built-in motions (body/pose_coverage.hpp: the procedural ones, "coverage",
  /// "identity" and the range sweeps "sweep_<joint group>").
  std::vector<std::string> categories{"walk", "run", "jump", "jumping_jacks", "punch", "hop", "dance"};
  /// Built-in motions posed on the held-out subjects only (val and test splits):
  /// evaluation sets such as "identity" and the sweeps, never trained on.
  std::vector<std::string> test_categories;
  int sequences_per_category = 1;  ///< per subject
  int coverage_sequences = 8;      ///< per subject, of "coverage" (when listed; each a new draw)
  int coverage_frames = 192;       ///< frames of each coverage sequence
  BvhClipsConfig bvh;              ///< motion capture on the same bodies (optional)
  int frames = 96;             ///< frames of activity per sequence
  int hold_frames = 0;         ///< frames easing into and holding the rest pose at the end
  double fps = 30;
  double variation = 1.0;      ///< per-subject motion variation
  SoftTissueConfig soft_tissue;
  CaptureNoiseConfig capture_noise;
  void visit(ConfigVisitor& v);
};

struct AmassSourceConfig {
  std::string body_model;      ///< SMPL-H model .npz (e.g. smplh/male/model.npz), required
  std::string dmpl;            ///< optional DMPL .npz (eigvec), drives soft tissue from 'dmpls'
  std::vector<std::string> motions;  ///< AMASS .npz files or globs ("CMU/*/*_poses.npz")
  double fps = 30;             ///< resample to this rate
  int max_frames = 0;          ///< cut sequences longer than this (0: keep all)
  std::vector<std::string> test_subjects;  ///< subject names (parent folder) held out
  std::vector<std::string> category_keywords{"walk", "run", "jump", "punch", "dance", "hop", "jack"};
  void visit(ConfigVisitor& v);
};

struct MakeDatasetConfig {
  std::string source = "builtin";  ///< "builtin" or "amass"
  std::string out = "data/demo";   ///< dataset folder
  bool compress = false;           ///< deflate the sequence files
  BuiltinSourceConfig builtin;
  AmassSourceConfig amass;
  void visit(ConfigVisitor& v);
};

struct MakeDatasetResult {
  std::string manifest;
  int sequences = 0;
  long frames = 0;
  double seconds = 0;
};

/// Writes the dataset. Throws InputError for bad sources (missing files, no
/// motions matched) or an existing dataset folder without `overwrite`.
MakeDatasetResult makeDataset(const MakeDatasetConfig& config, bool overwrite, bool progress = true);

}  // namespace trj
