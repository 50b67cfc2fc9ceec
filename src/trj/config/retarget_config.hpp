// `trj retarget`'s configuration (configs/retarget.json); flags override it.
#pragma once

#include <string>
#include <vector>

#include "trj/config/json_config.hpp"

namespace trj {

/// How target meshes are read (io/mesh_import.hpp) and prepared (retarget/target_mesh.hpp).
struct RetargetMeshInput {
  std::string name;              ///< the mesh (or node) of a scene file to take; empty: all, merged
  std::string units = "auto";    ///< the file's unit: auto (as stated, else metres), m, cm, mm, in, ft
  std::string up_axis = "auto";  ///< the file's up axis: auto (as stated, else +y), +y, -y, +z, -z, +x, -x
  double weld_tolerance = 1e-6;  ///< weld vertices closer than this times the bounding-box diagonal
                                 ///< (0: exact duplicates only; -1: no welding)
  void visit(ConfigVisitor& v);
};

struct RetargetOutputs {
  bool pc2 = true;           ///< animation.pc2: Blender's Mesh Cache modifier
  bool gltf = true;          ///< animation.glb: glTF 2.0 with morph-target animation
  std::string gltf_units = "metres";  ///< animation.glb in "metres" (glTF's unit) or the
                                      ///< "input" file's units; Y up either way
  bool obj_sequence = false; ///< obj/frame_00000.obj ...
  bool preview = false;      ///< preview/contact_sheet.png and preview.gif
  int preview_frames = 8;    ///< frames on the contact sheet
  int preview_size = 384;    ///< panel size, pixels
  void visit(ConfigVisitor& v);
};

struct RetargetConfig {
  std::string checkpoint;            ///< a trj train checkpoint; empty with no `checkpoints`
                                     ///< and no `model`: a shipped model (below)
  /// Further checkpoints to choose from (retarget.hpp, chooseCheckpoint): the one
  /// trained on the motion's built-in category, else one trained on every category.
  std::vector<std::string> checkpoints;
  std::string model;                 ///< a shipped model by name (models/manifest.json); empty with no
                                     ///< checkpoint: the shipped model trained on the motion's category,
                                     ///< else the general one
  std::string motion = "walk";       ///< AMASS .npz, .bvh or a built-in motion name
  std::string joint_map;             ///< BVH joint map (empty: the shipped CMU map)
  std::vector<std::string> meshes;   ///< mesh files (OBJ, FBX, glTF/GLB, PLY, STL, OFF, DAE) or globs (required)
  RetargetMeshInput mesh;            ///< how they are read
  std::string out = "out/retarget";  ///< one folder per mesh inside
  int frames = 0;                    ///< built-in motions: length (0: 150); files: cut (0: all)
  int64_t seed = 0;                  ///< built-in motions: style
  std::vector<double> betas;         ///< body shape for f_R; empty: the beta-predictor's
  bool global_motion = true;         ///< apply the source's root rotation and translation
  std::string translation = "root_anchor";  ///< how each solved frame is placed: "root_anchor"
                                     ///< (the vertices around the root joint keep their rest
                                     ///< place, as the training frame does) or "centroid"
                                     ///< (the rest mesh's centroid, as the release does)
  bool wks_cache = true;
  int jobs = 1;                      ///< meshes retargeted at once, each on threads / jobs
                                     ///< threads (for many small meshes)
  RetargetOutputs outputs;
  void visit(ConfigVisitor& v);
};

}  // namespace trj
