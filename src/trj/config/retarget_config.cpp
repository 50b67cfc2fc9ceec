#include "trj/config/retarget_config.hpp"

namespace trj {

void RetargetMeshInput::visit(ConfigVisitor& v) {
  v.field("name", name, "the mesh or node of a scene file to take (empty: every mesh, merged)");
  v.field("units", units, "the file's length unit", {"auto", "m", "cm", "mm", "in", "ft"});
  v.field("up_axis", up_axis, "the file's up axis", {"auto", "+y", "-y", "+z", "-z", "+x", "-x", "y", "z", "x"});
  v.field("weld_tolerance", weld_tolerance, "weld distance relative to the bounding-box diagonal (0 exact, -1 off)",
          Range{-1, 0.01});
}

void RetargetOutputs::visit(ConfigVisitor& v) {
  v.field("pc2", pc2, "write animation.pc2");
  v.field("gltf", gltf, "write animation.glb");
  v.field("gltf_units", gltf_units, "animation.glb in metres or the input file's units", {"metres", "input"});
  v.field("obj_sequence", obj_sequence, "write one OBJ per frame");
  v.field("preview", preview, "render a contact sheet and a GIF");
  v.field("preview_frames", preview_frames, "frames on the contact sheet", Range{1, 64});
  v.field("preview_size", preview_size, "preview panel size in pixels", Range{64, 4096});
}

void RetargetConfig::visit(ConfigVisitor& v) {
  v.field("checkpoint", checkpoint, "checkpoint written by trj train (empty: the shipped general model)");
  v.field("checkpoints", checkpoints, "more checkpoints; the one trained on the motion's category is used, else a general one");
  v.field("model", model, "a shipped model by name (trj models lists them; empty: chosen by the motion)");
  v.field("motion", motion, "AMASS .npz, .bvh or built-in motion name");
  v.field("joint_map", joint_map, "BVH joint map JSON");
  v.field("meshes", meshes, "target meshes: OBJ, FBX, glTF/GLB, PLY, STL, OFF, DAE (files or globs)");
  v.section("mesh", mesh);
  v.field("out", out, "output folder");
  v.field("frames", frames, "motion length or cut", nonNegative());
  v.field("seed", seed, "built-in motion style", nonNegative());
  v.field("betas", betas, "body shape for the residual network (empty: predicted)");
  v.field("global_motion", global_motion, "apply the source's root rotation and translation");
  v.field("translation", translation, "placement of each frame", {"root_anchor", "centroid"});
  v.field("wks_cache", wks_cache, "cache WKS on disk");
  v.field("jobs", jobs, "meshes retargeted at once (each on threads / jobs threads)", Range{1, 256});
  v.section("outputs", outputs);
}

}  // namespace trj
