// Where the frames of a preview panel come from: a still mesh, a PC2 point cache on a
// mesh's faces, or a sequence of OBJ files (one per frame) with fixed faces.
#pragma once

#include <string>
#include <vector>

#include "trj/geometry/mesh.hpp"
#include "trj/render/animation.hpp"

namespace trj {

/// A single-frame panel showing `mesh`.
AnimatedMesh stillPanel(const Mesh& mesh, const std::string& label = "");

/// The frames of the PC2 file `pc2Path` on the faces of `mesh` (whose name, for
/// errors, is `meshName`). Throws InputError naming the PC2 file when it is invalid
/// (see readPc2), has no samples, or its point count differs from the mesh's #V.
AnimatedMesh pc2Panel(const Mesh& mesh, const std::string& meshName, const std::string& pc2Path,
                      const std::string& label = "");

/// The ground truth of the dataset sequence named `sequence` in the dataset folder
/// `dataset` (io/dataset.hpp), in the networks' canonical frame, with the removed
/// root translation put back when `withTrans` so that travel shows. Throws
/// InputError naming the dataset when it has no such sequence (with a hint).
AnimatedMesh datasetPanel(const std::string& dataset, const std::string& sequence, bool withTrans = true,
                          const std::string& label = "");

/// The files matching a shell pattern (`*`, `?`, `[...]`), sorted so that embedded
/// numbers compare by value ("f2.obj" before "f10.obj"). Throws InputError naming
/// the pattern when nothing matches.
std::vector<std::string> expandFramePattern(const std::string& pattern);

/// One frame per OBJ file matching `pattern` (expandFramePattern order). Faces come
/// from `faces` when given, else from the first file; every file must have the same
/// #V (and, without `faces`, the same faces). Throws InputError naming the pattern
/// or the offending file.
AnimatedMesh objSequencePanel(const std::string& pattern, const Mesh* faces = nullptr,
                              const std::string& label = "");

/// What `trj render` shows, panel by panel.
struct PanelSources {
  std::string mesh;                    ///< OBJ: a still, or the faces for pc2 / objSequences
  std::vector<std::string> pc2;        ///< one panel each
  std::vector<std::string> pc2Meshes;  ///< empty, or the OBJ whose faces each pc2 uses
  std::vector<std::string> objSequences;  ///< patterns, one panel each
  std::string dataset;                 ///< dataset folder for `sequences`
  std::vector<std::string> sequences;  ///< dataset sequences by name, one panel each
  std::string labels;                  ///< comma-separated, one per panel, or empty
};

/// The panels of `sources`: one per PC2 (in order), then one per OBJ sequence,
/// then one per dataset sequence; with none, the mesh as a still. Throws
/// InputError naming the option at fault ("--mesh", "--pc2 f.pc2", "--sequence",
/// "--labels '...'") for counts that do not match, a PC2 without a mesh, sequences
/// without a dataset, nothing to render, or any file the panels refuse.
std::vector<AnimatedMesh> assemblePanels(const PanelSources& sources);

}  // namespace trj
