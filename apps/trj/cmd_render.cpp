// trj render: preview images of a mesh, an animated mesh or several side by side.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "trj/core/error.hpp"
#include "trj/render/preview.hpp"
#include "trj/render/sources.hpp"

namespace trj::cli {

namespace {

struct RenderArgs {
  PanelSources sources;
  std::string outDir, size = "512x512";
  int every = 1, contactSheet = 0;
  bool gif = false, mp4 = false, noPng = false, noGround = false, overwrite = false;
  double fps = 30, azimuth = 35, elevation = 15;
};

void parseSize(const std::string& s, int& w, int& h) {
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') || w < 16 ||
      h < 16 || w > 8192 || h > 8192)
    throw InputError("--size '" + s + "'", "expected WxH with each side 16..8192, e.g. 512x512");
}

int runRender(const RenderArgs& a) {
  std::vector<AnimatedMesh> panels = assemblePanels(a.sources);
  AnimationStyle style;
  parseSize(a.size, style.width, style.height);
  style.view.azimuthDegrees = a.azimuth;
  style.view.elevationDegrees = a.elevation;
  style.scene.ground = !a.noGround;
  AnimationRenderer renderer(std::move(panels), style);

  PreviewOptions o;
  o.outDir = a.outDir;
  o.every = a.every;
  o.pngFrames = !a.noPng;
  o.contactSheet = a.contactSheet;
  o.gif = a.gif;
  o.mp4 = a.mp4;
  o.fps = a.fps;
  o.overwrite = a.overwrite;
  PreviewResult r = writePreviews(renderer, o);
  int pngs = 0;
  for (const auto& f : r.files) {
    if (f.find("/frames/frame_") != std::string::npos)
      ++pngs;
    else
      std::printf("%s\n", f.c_str());
  }
  if (pngs) std::printf("%s/frames/ (%d PNG frames)\n", a.outDir.c_str(), pngs);
  std::fprintf(stderr, "render: %d frame%s in %.1f s%s\n", r.framesRendered, r.framesRendered == 1 ? "" : "s", r.seconds,
               r.mp4FellBackToGif ? " (no ffmpeg on PATH: GIF instead of MP4)" : "");
  return 0;
}

}  // namespace

void addRender(CLI::App& app, Runner& run) {
  auto* sub = app.add_subcommand(
      "render",
      "render a mesh, an animated mesh (PC2 or OBJ sequence) or several side by side to PNG "
      "frames, a contact sheet, a GIF or an MP4");
  sub->footer(std::string("Panels: one per --pc2 (in order), then one per --obj-seq, then one per --sequence. With "
                          "neither, the mesh itself as a still.\nA Z-up (FBX) mesh is turned Y up, as retarget does; the camera is "
                          "fitted once to the whole motion.\n") +
              kExitCodes);
  auto a = std::make_shared<RenderArgs>();
  sub->add_option("mesh", a->sources.mesh, "mesh file (OBJ, FBX, glTF, PLY, STL, OFF, DAE): a still, or the faces for --pc2 / --obj-seq");
  sub->add_option("--pc2", a->sources.pc2, "PC2 point cache of the mesh's vertices (repeatable: one panel each)")
      ->allow_extra_args(false);
  sub->add_option("--mesh", a->sources.pc2Meshes, "mesh file whose faces the matching --pc2 uses (repeatable, one per --pc2)")
      ->allow_extra_args(false);
  sub->add_option("--obj-seq", a->sources.objSequences, "quoted glob of OBJ frames, e.g. 'out/frame_*.obj' (repeatable)")
      ->allow_extra_args(false);
  sub->add_option("--dataset", a->sources.dataset, "dataset folder (trj make-dataset) for --sequence");
  sub->add_option("--sequence", a->sources.sequences, "a dataset sequence's ground truth by name (repeatable)")
      ->allow_extra_args(false);
  sub->add_option("--labels", a->sources.labels, "comma-separated panel labels, e.g. 'ground truth,TRJ,NJF'");
  sub->add_option("--out-dir", a->outDir, "output folder (frames/, contact_sheet.png, preview.gif/.mp4)")
      ->required();
  sub->add_option("--frames", a->every, "render every n-th frame")->capture_default_str();
  sub->add_option("--size", a->size, "size of one panel, WxH")->capture_default_str();
  sub->add_option("--contact-sheet", a->contactSheet, "N evenly spaced frames in contact_sheet.png (0: none)")
      ->capture_default_str();
  sub->add_flag("--gif", a->gif, "write preview.gif");
  sub->add_flag("--mp4", a->mp4, "write preview.mp4 through ffmpeg (a GIF instead when ffmpeg is missing)");
  sub->add_option("--fps", a->fps, "frame rate of the motion; GIF/MP4 play every n-th frame at fps/n")
      ->capture_default_str();
  sub->add_flag("--no-png", a->noPng, "do not write the per-frame PNGs");
  sub->add_flag("--no-ground", a->noGround, "no ground plane or shadow");
  sub->add_flag("--overwrite", a->overwrite, "replace an earlier render in --out-dir (else exit 1)");
  sub->add_option("--azimuth", a->azimuth, "camera azimuth, degrees (0: front)")->capture_default_str();
  sub->add_option("--elevation", a->elevation, "camera elevation, degrees")->capture_default_str();
  sub->callback([&run, a] { run = [a] { return runRender(*a); }; });
}

}  // namespace trj::cli
