// trj export-model: a checkpoint's model without its training state, for shipping.
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "trj/train/export_model.hpp"

namespace trj::cli {

void addExportModel(CLI::App& app, Runner& run) {
  struct Opts { std::string checkpoint, out; bool overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("export-model",
                                 "write a checkpoint's model and meta without optimizer state, for shipping "
                                 "(retarget, eval and warm starts read it; training cannot resume from it)");
  sub->footer(kExitCodes);
  sub->add_option("--checkpoint", o->checkpoint, "checkpoint from trj train")->required();
  sub->add_option("--out", o->out, "output file (.pt)")->required();
  sub->add_flag("--overwrite", o->overwrite, "replace an existing output file");
  sub->callback([&run, o] {
    run = [o] {
      ExportedModel m = exportModel(o->checkpoint, o->out, o->overwrite);
      spdlog::info("wrote {} ({} parameters, {:.1f} MB)", m.path, m.parameters, double(m.bytes) / 1e6);
      return 0;
    };
  });
}

}  // namespace trj::cli
