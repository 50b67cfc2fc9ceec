// glTF 2.0 binary (.glb) export of an animated triangle mesh, so that an animation
// computed by trj plays in common viewers (three.js and its gltf-viewer, Blender's
// importer, the Khronos sample viewer, Filament-based viewers). trj writes glTF and
// never reads it: the tests read the files back with tinygltf
// (tests/support/gltf.hpp).
//
// Layout (all core glTF 2.0, no extension):
// - One binary file: the 12-byte header, a JSON chunk padded with spaces to 4 bytes,
//   a BIN chunk padded with zeros. Every bufferView starts on a 4-byte boundary.
// - The base geometry is the rest mesh: POSITION, NORMAL (area-weighted vertex
//   normals of the rest pose) and the triangles as UNSIGNED_SHORT indices when
//   #V <= 65535, else UNSIGNED_INT (65535 is the primitive-restart value glTF forbids).
// - Per-vertex motion is stored as morph targets: frame k is one target holding the
//   displacement (frame k - rest) as a POSITION accessor with its exact min/max.
//   NORMAL targets are optional (GltfOptions::morphNormals, off by default to halve
//   the size): without them viewers shade every frame with the rest pose's normals,
//   which looks wrong where the motion rotates the surface a lot.
// - Frames are split into consecutive chunks of at most `targetsPerMesh` frames.
//   Each chunk is its own mesh and node; neighbouring chunks share their boundary
//   frame. Within a chunk a LINEAR weights channel, keyed at its frames' times
//   (frame k at k / fps seconds), holds one-hot weights, so the mesh at any time is
//   the linear blend of the two frames around it. A STEP scale channel shows exactly
//   one chunk node at a time (scale 1, the others 0), switching at the shared frames.
//   Why chunks and not one mesh with one target per frame: morph targets live in a
//   GPU texture array with one layer per target, and WebGL 2 / GL ES 3.0 guarantee
//   only 256 layers (Filament caps targets at 256; three.js does not check the
//   device limit), and one mesh would need T x T weights (36 MB for 3000 frames),
//   which Blender imports as T F-curves of T keys each. With chunks of 32 the
//   weights cost about 4 (targetsPerMesh + 1) bytes a frame (0.4 MB for 3000).
// - A single frame is written as a static mesh (no animation: a clip of length 0
//   confuses players). Viewers that loop the clip show frame 0 again at its end.
// - Every chunk mesh has its own POSITION/NORMAL accessors, all aliasing the same
//   rest-pose bytes: loaders that cache geometry by attribute accessors only (older
//   three.js GLTFLoader did) would otherwise give every chunk the first chunk's
//   targets.
// - Size: 12 #V bytes a frame (24 with morphNormals), plus about 0.45 KiB of JSON and
//   weights a frame (measured: 6889 vertices x 3000 frames = 249 MB, 83.1 KB a frame,
//   written in 1.9 s with 14 MB peak memory). A .glb is limited to 4 GiB, about
//   50,000 frames of a 6890-vertex body.
// - mesh.weights starts each chunk at its first frame; mesh.extras.targetNames names
//   the targets "frame <k>" (k counted from 0 over the whole motion), the convention
//   three.js and Blender read.
// - Axes and units: glTF requires +Y up, +Z forward and metres. trj's meshes and
//   motions already use Y up and metres, so coordinates are written unchanged.
// - Checked outside the test suite: the Khronos glTF-Validator reports no issue on
//   these files, and three.js r187 (GLTFLoader, AnimationMixer) reproduces the frames
//   and the halfway blends to 3e-7.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "trj/geometry/mesh.hpp"

namespace trj {

/// How a .glb animation is laid out (see the top of this file).
struct GltfOptions {
  /// Morph targets (frames) per chunk mesh, at least 2. 256 is the most that every
  /// WebGL 2 / GL ES 3.0 viewer can hold; a value >= the frame count puts the whole
  /// motion in one mesh (T x T weights).
  int targetsPerMesh = 32;
  /// Also store NORMAL displacements per frame (twice the size, correct shading).
  bool morphNormals = false;
  /// Name of the scene, the root node and the animation; chunk nodes and meshes are
  /// named "<name> frames <first>-<last>".
  std::string name = "trj";
};

/// Streams an animation to a .glb: frames go to a temporary file next to `path`
/// ("<path>.frames-<pid>-<n>.tmp") as they arrive, so memory stays O(#V + frames)
/// whatever the motion's length (per frame only a bounding box is kept).
/// finish() writes the .glb (JSON, then the BIN chunk copied from the temporary in
/// blocks) to a temporary and renames it over `path`. Destroying the writer without
/// a successful finish() removes the temporaries and leaves `path` as it was.
/// Not thread-safe; one writer per output path at a time.
class GltfAnimationWriter {
 public:
  /// `restMesh`: the base geometry (#V by 3, metres, Y up; #F >= 1 triangles).
  /// `expectedFrames`: the number of frames that addFrame() will receive (finish()
  /// checks it), or 0 if unknown (then any number >= 1 is accepted). `fps`: frames
  /// per second, frame k is shown at k / fps seconds.
  /// Throws InputError(path, ...) for a non-finite or negative `fps`, a negative
  /// `expectedFrames`, a mesh without vertices or faces, a face index out of range,
  /// a coordinate that is not a finite float32, `options.targetsPerMesh` < 2, or an
  /// expected size above the 4 GiB limit of a .glb; RuntimeFailure if the folder or
  /// the temporary file cannot be created.
  GltfAnimationWriter(std::string path, const Mesh& restMesh, int expectedFrames, double fps,
                      GltfOptions options = {});
  ~GltfAnimationWriter();
  GltfAnimationWriter(GltfAnimationWriter&&) noexcept;
  GltfAnimationWriter& operator=(GltfAnimationWriter&&) noexcept;
  GltfAnimationWriter(const GltfAnimationWriter&) = delete;
  GltfAnimationWriter& operator=(const GltfAnimationWriter&) = delete;

  /// Appends the next frame: #V by 3 positions in the rest mesh's vertex order
  /// (metres). Throws InputError(path, ...) if `V` has another #V, or a coordinate
  /// or its displacement from the rest pose is not a finite float32 (the frame is
  /// then not added and the writer stays usable), or if the file would pass 4 GiB.
  /// Throws RuntimeFailure for a write error on the temporary (the writer is then
  /// unusable), after finish(), or for a frame beyond `expectedFrames`.
  void addFrame(const Vertices& V);

  /// Writes the .glb atomically and removes the temporary. Throws InputError(path,
  /// ...) if no frame was added; RuntimeFailure if `expectedFrames` > 0 and a
  /// different number of frames was added (fewer frames than announced is an error:
  /// a short file would pass for the full motion), on an I/O error, or if called
  /// twice. After a throw the writer is finished: temporaries are gone, `path` is
  /// untouched.
  void finish();

  /// Frames added so far.
  int frames() const;
  /// The output path given to the constructor.
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot export: every frame of `frames` (each #V by 3, metres) through a
/// GltfAnimationWriter with expectedFrames = frames.size(). Throws as the writer.
void writeGltfAnimation(const std::string& path, const Mesh& mesh,
                        const std::vector<Vertices>& frames, double fps,
                        const GltfOptions& options = {});

}  // namespace trj
