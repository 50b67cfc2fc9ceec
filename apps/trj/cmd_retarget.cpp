// trj retarget: animate OBJ meshes of any topology with a motion.
#include "commands.hpp"
#include "trj/config/json_config.hpp"
#include "trj/retarget/retarget.hpp"

namespace trj::cli {

void addRetarget(CLI::App& app, Runner& run) {
  struct Opts {
    std::string config, motion, out, jointMap, model;
    std::vector<std::string> checkpoints, meshes, set;
    int frames = -1, jobs = 0;
    bool preview = false, objSequence = false, overwrite = false;
  };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("retarget", "animate target meshes (OBJ, FBX, glTF, PLY, STL, OFF, DAE; any topology) with a motion");
  sub->footer(std::string("Motions: an AMASS .npz, a .bvh (through --joint-map, default the CMU map) or a built-in\n"
                          "name (walk, run, jump, jumping_jacks, punch, hop, dance, coverage, identity, sweep_<joint>).\n"
                          "Checkpoint: the one trained on a built-in motion's category, else a general one; with\n"
                          "no --checkpoint, the same choice among the shipped models (trj models lists them).\n"
                          "Outputs per mesh in <out>/<mesh name>/: animation.pc2, animation.glb, summary.json,\n"
                          "obj/ (--obj-seq), preview/ (--preview). PC2 and OBJ frames in the input file's own\n"
                          "coordinates and units; animation.glb Y up, in metres (key 'outputs.gltf_units').\n"
                          "Mesh files: units and up axis as the file states (FBX, glTF, DAE) or metres and Y up;\n"
                          "--set mesh.units=cm, mesh.up_axis=+z, mesh.name=Body (one mesh of a scene) override.\n") + kExitCodes);
  sub->add_option("--config", o->config, "JSON config (configs/retarget.json); flags override it");
  sub->add_option("--checkpoint", o->checkpoints,
                  "checkpoint from trj train (repeatable: the one trained on the motion's category is used, else a "
                  "general one; none: the shipped models, chosen the same way)")
      ->allow_extra_args(false);
  sub->add_option("--model", o->model, "a shipped model by name (trj models lists them), instead of --checkpoint");
  sub->add_option("--motion", o->motion, "motion: file or built-in name");
  sub->add_option("--mesh", o->meshes, "target mesh files (.obj .fbx .gltf .glb .ply .stl .off .dae) or quoted globs (repeatable)");
  sub->add_option("--out", o->out, "output folder");
  sub->add_option("--joint-map", o->jointMap, "BVH joint-name map (JSON)");
  sub->add_option("--frames", o->frames, "built-in motions: length; files: cut to this many frames");
  sub->add_option("--jobs", o->jobs, "meshes retargeted at once, each on threads / jobs threads (many small meshes)")
      ->check(CLI::PositiveNumber);
  sub->add_flag("--preview", o->preview, "render a contact sheet and a GIF per mesh");
  sub->add_flag("--obj-seq", o->objSequence, "also write one OBJ per frame");
  sub->add_flag("--overwrite", o->overwrite, "replace earlier results in <out>/<mesh name>/ (else exit 1)");
  sub->add_option("--set", o->set, "override a config key (repeatable)");
  sub->callback([&run, o] {
    run = [o] {
      nlohmann::json j = o->config.empty() ? nlohmann::json::object() : readJsonFile(o->config);
      for (const auto& s : o->set) applyOverride(j, s);
      if (!o->checkpoints.empty()) {
        j["checkpoint"] = o->checkpoints.front();
        j["checkpoints"] = std::vector<std::string>(o->checkpoints.begin() + 1, o->checkpoints.end());
      }
      if (!o->model.empty()) j["model"] = o->model;
      if (!o->motion.empty()) j["motion"] = o->motion;
      if (!o->meshes.empty()) j["meshes"] = o->meshes;
      if (!o->out.empty()) j["out"] = o->out;
      if (!o->jointMap.empty()) j["joint_map"] = o->jointMap;
      if (o->frames >= 0) j["frames"] = o->frames;
      if (o->jobs > 0) j["jobs"] = o->jobs;
      if (o->preview) j["outputs"]["preview"] = true;
      if (o->objSequence) j["outputs"]["obj_sequence"] = true;
      RetargetConfig cfg = parseConfig<RetargetConfig>(j, o->config.empty() ? "retarget flags" : o->config);
      retarget(cfg, true, o->overwrite);
      return 0;
    };
  });
}

}  // namespace trj::cli
