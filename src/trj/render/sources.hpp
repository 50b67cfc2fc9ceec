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

}  // namespace trj
