// trj make-mesh: write a built-in mesh (a body of any shape and resolution, or a
// non-humanoid) as OBJ: targets for trying retarget without any download.
#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "trj/body/builtin_body.hpp"
#include "trj/core/error.hpp"
#include "trj/core/outputs.hpp"
#include "trj/geometry/shapes.hpp"
#include "trj/io/obj.hpp"

namespace trj::cli {

void addMakeMesh(CLI::App& app, Runner& run) {
  struct Opts { std::string kind = "body", out; int faces = 8000; int64_t seed = 1000; std::vector<double> betas; int level = 4; bool overwrite = false; };
  auto o = std::make_shared<Opts>();
  auto* sub = app.add_subcommand("make-mesh", "write a built-in mesh as OBJ: a body (random or given shape) or a non-humanoid pawn");
  sub->footer(kExitCodes);
  sub->add_option("kind", o->kind, "body or pawn")->check(CLI::IsMember({"body", "pawn"}))->capture_default_str();
  sub->add_option("--out", o->out, "OBJ path")->required();
  sub->add_option("--faces", o->faces, "body: triangles (snapped to 508 n^2)")->capture_default_str();
  sub->add_option("--seed", o->seed, "body: shape drawn from this seed (unless --betas)")->capture_default_str();
  sub->add_option("--betas", o->betas, "body: shape coefficients (up to 16)");
  sub->add_option("--level", o->level, "pawn: subdivision level 1..6")->capture_default_str();
  sub->add_flag("--overwrite", o->overwrite, "replace an existing --out file (else exit 1)");
  sub->callback([&run, o] {
    run = [o] {
      refuseToReplace(o->out, o->overwrite, "exists");
      Mesh m;
      std::string what;
      if (o->kind == "body") {
        Eigen::VectorXd b = o->betas.empty() ? sampleBuiltinBetas(uint64_t(o->seed))
                                             : Eigen::Map<const Eigen::VectorXd>(o->betas.data(), Eigen::Index(o->betas.size()));
        if (b.size() > kBuiltinShapeCount) throw InputError("--betas", "at most 16 shape coefficients");
        m = builtinMesh(o->faces, b);
        what = "built-in body";
      } else {
        m = pawnMesh(o->level);
        what = "pawn";
      }
      writeObj(o->out, m, "trj make-mesh " + o->kind + ": " + what + ", metres, Y up");
      spdlog::info("wrote {} ({} vertices, {} faces): {}", what, m.numVertices(), m.numFaces(), o->out);
      return 0;
    };
  });
}

}  // namespace trj::cli
