// trj info: describe a mesh, a body model, a motion (AMASS .npz or BVH), a point
// cache or a dataset folder, as text or JSON.
#include <iostream>

#include "commands.hpp"
#include "trj/data/file_info.hpp"

namespace trj::cli {

void addInfo(CLI::App& app, Runner& run) {
  struct Opts { std::string path; bool json = false; };
  auto opts = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("info", "describe a mesh (.obj .fbx .gltf .glb .ply .stl .off .dae), body model or AMASS motion (.npz), BVH clip, PC2 cache or dataset folder");
  sub->footer(kExitCodes);
  sub->add_option("path", opts->path, "file or dataset folder to describe")->required();
  sub->add_flag("--json", opts->json, "print JSON instead of text");
  sub->callback([&run, opts] {
    run = [opts] {
      if (opts->json) {
        nlohmann::json j = describeFile(opts->path);
        j["path"] = opts->path;
        std::cout << j.dump(2) << "\n";
      } else {
        std::cout << describeFileText(opts->path);
      }
      return 0;
    };
  });
}

}  // namespace trj::cli
