// A user's target mesh made ready for the networks, and the way back.
//
// - Turn Y up: a file whose up axis is not +Y (a Z-up FBX, key 'mesh.up_axis') is
//   rotated for the networks, and outputs are rotated back to the file's frame.
// - Weld: vertices at one position (UV seams, split normals, STL's per-corner
//   vertices) are joined before the operators are built, so that a seam does not cut
//   the surface into pieces (geometry/weld.hpp). Welded vertices share one solved
//   position in every output frame.
// - Repair: degenerate and duplicate faces are dropped (geometry/mesh_info.hpp);
//   vertices no face uses are kept in the output and follow their nearest used
//   vertex, so every output frame has exactly the input's vertex count (what
//   Blender's Mesh Cache needs).
// - Normalise: the mesh is scaled uniformly so that its height (Y extent) matches
//   the training bodies', and translated so that its bounding box sits where
//   theirs does (feet on the same floor, centred in X and Z). Outputs are mapped
//   back to the input's own units and placement.
// - Several components: the largest is animated by the solve; every other one
//   keeps its offset to the nearest vertex of the largest (so eyes, buttons or a
//   separate head follow the body instead of floating at their rest centroid).
// Refused (InputError): non-finite coordinates, no usable faces, zero height or
// zero area.
#pragma once

#include <string>
#include <vector>

#include "trj/geometry/mesh.hpp"

namespace trj {

/// How a mesh as read becomes the networks' input (the config's 'mesh' section).
struct MeshPreparation {
  /// File coordinates to Y up (column vectors), ImportedMesh::toYUp.
  Eigen::Matrix3d toYUp = Eigen::Matrix3d::Identity();
  /// Vertices closer than this times the bounding-box diagonal are welded; 0: exact
  /// duplicates only; negative: no welding.
  double weldTolerance = 1e-6;
};

struct TargetMesh {
  std::string path;
  Mesh original;             ///< as read, in the file's coordinates
  Eigen::Matrix3d toYUp = Eigen::Matrix3d::Identity();  ///< file -> Y up (column vectors)
  int welded = 0;            ///< input vertices joined to another by the weld
  double weldDistance = 0;   ///< the weld's absolute tolerance, file units
  Mesh prepared;             ///< repaired and normalised: what the networks see
  double scale = 1;          ///< prepared = scale * original + offset (per vertex in use)
  Eigen::RowVector3d offset = Eigen::RowVector3d::Zero();
  std::vector<int> preparedIndex;   ///< per original vertex: its index in `prepared`, or -1
                                    ///< (welded vertices share one)
  std::vector<int> followIndex;     ///< per original vertex not in `prepared`: the prepared vertex it follows
  std::vector<int> component;       ///< per prepared vertex: its component
  int mainComponent = 0;            ///< the largest component
  std::vector<int> anchor;          ///< per prepared vertex: its anchor on the main component (itself there)
  std::vector<std::string> warnings;

  /// Maps prepared-space frame positions (#prepared V x 3, already placed) back to
  /// the original vertex order, units and axes: #original V x 3.
  Vertices restore(const Vertices& prepared) const;
  /// Places a solved frame (each component centred) in prepared space: the main
  /// component at its rest centroid, others at their rest offset to their anchor.
  Vertices place(const Vertices& centredSolve) const;
};

/// Reads (io/mesh_import.hpp, default options) and prepares `path`.
/// `trainBboxMin/Max` describe the training bodies (checkpoint meta train_stats).
TargetMesh prepareTargetMesh(const std::string& path, const Eigen::RowVector3d& trainBboxMin,
                             const Eigen::RowVector3d& trainBboxMax);
/// Same, for a mesh already in memory (`name` is used in messages).
TargetMesh prepareTargetMesh(const Mesh& mesh, const std::string& name, const Eigen::RowVector3d& trainBboxMin,
                             const Eigen::RowVector3d& trainBboxMax, const MeshPreparation& how = {});

}  // namespace trj
