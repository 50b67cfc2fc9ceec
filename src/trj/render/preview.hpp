// Writing the previews of an animation: PNG frames, a contact sheet, an animated GIF
// and an MP4 (when ffmpeg is installed). Frames are rendered in parallel, several
// worker threads each with its own buffers; outputs are written atomically.
#pragma once

#include <string>
#include <vector>

#include "trj/render/animation.hpp"

namespace trj {

/// What to write, all into `outDir` (created if missing):
///   frames/frame_<t>.png  (t = source frame index, 5 digits)
///   contact_sheet.png, <name>.gif, <name>.mp4
struct PreviewOptions {
  std::string outDir;
  int every = 1;            ///< render the frames 0, every, 2 every, ... (>= 1)
  bool pngFrames = true;    ///< one PNG per rendered frame
  int contactSheet = 0;     ///< this many evenly spaced frames in contact_sheet.png (0: none)
  bool gif = false;         ///< animated GIF of the rendered frames
  bool mp4 = false;         ///< MP4; without ffmpeg on PATH a warning and a GIF instead
  /// Frame rate of the source animation. GIF and MP4 show the rendered frames at
  /// fps / every, so the motion plays in real time.
  double fps = 30;
  std::string name = "preview";  ///< base name of the GIF and MP4
  int threads = 0;          ///< worker threads; 0: workerThreads() (the CLI's --threads)
  bool progress = true;     ///< report through trj::Progress
  /// Replace earlier previews in outDir (frames/ is emptied first); otherwise any of
  /// the files this call would write that exists is an OutputExists error (exit 1).
  bool overwrite = false;
};

/// What writePreviews did.
struct PreviewResult {
  std::vector<std::string> files;  ///< every file written, in the order written
  int framesRendered = 0;          ///< frames rendered (contact-sheet extras included)
  double seconds = 0;              ///< wall-clock time
  bool mp4FellBackToGif = false;   ///< an MP4 was asked for but ffmpeg is missing
};

/// Renders and writes the previews of `renderer`. Throws InputError for bad options
/// (every < 1, fps <= 0, contactSheet < 0, empty outDir, nothing to write) and
/// RuntimeFailure when writing fails; files already complete stay in place.
PreviewResult writePreviews(const AnimationRenderer& renderer, const PreviewOptions& options);

}  // namespace trj
