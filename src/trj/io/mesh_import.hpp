// Reading the meshes users have: OBJ, PLY and OFF through trj's own readers
// (io/obj.hpp, io/ply.hpp, io/off.hpp: assimp's PLY and OFF readers hang, abort, crash
// or over-allocate on malformed files), and FBX, glTF/GLB, STL and Collada (DAE)
// through assimp (libassimp-dev). Every
// format ends as one triangle mesh in the file's own coordinates (scene-graph node
// transforms applied), with what is known or assumed about its units and up axis,
// so that callers can turn it Y up for the networks and give results back in the
// file's frame. Rigs are not used: a skeleton or skinning weights in the file are
// ignored, and a note says so.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "trj/geometry/mesh.hpp"

namespace trj {

struct MeshImportOptions {
  /// The mesh to take, by its mesh or node name; empty: every mesh of the file,
  /// merged into one (in scene-graph order).
  std::string name;
  /// The file's length unit: "auto" (what the file states; metres where it states
  /// nothing) or one of "m", "cm", "mm", "in", "ft" to override.
  std::string units = "auto";
  /// The file's up axis: "auto" (what the file states; +y where it states nothing)
  /// or one of "+y", "-y", "+z", "-z", "+x", "-x" to override.
  std::string upAxis = "auto";
};

/// Extensions (lower case, with the dot) readMesh() reads.
const std::vector<std::string>& meshFileExtensions();

/// The lengths `units` may name ("m", "cm", ...) in metres; 0 for an unknown name.
double metresPerUnitOf(const std::string& units);

struct ImportedMesh {
  Mesh mesh;                  ///< triangles in the file's coordinates and units
  std::string format;         ///< "OBJ", "FBX", "glTF", "PLY", "STL", "OFF", "Collada"
  double metresPerUnit = 1;   ///< the length of one file unit in metres
  std::string units;          ///< how that was found: "centimetres (FBX UnitScaleFactor 1)", "metres (assumed: ...)"
  bool unitsAssumed = true;   ///< the file states no unit and none was given
  std::string upAxis = "+y";  ///< the file's up axis
  std::string upAxisSource;   ///< "FBX GlobalSettings UpAxis", "assumed: ...", "mesh.up_axis"
  bool upAxisAssumed = true;
  /// The rotation taking file coordinates to trj's Y-up frame (column vectors:
  /// p_yup = toYUp * p_file); the identity for a Y-up file.
  Eigen::Matrix3d toYUp = Eigen::Matrix3d::Identity();
  std::vector<std::string> meshesUsed;  ///< "Body: 5000 vertices, 9996 triangles", per part taken
  std::vector<std::string> notes;       ///< merged parts, ignored rig, dropped points and lines, ...
};

/// Reads `path` by its extension (meshFileExtensions()). Throws InputError naming the
/// file for: an unknown extension, a file assimp cannot read (its message), no
/// triangles, a non-finite coordinate, a `name` no mesh or node has (the names there
/// are listed), a bad `units` or `upAxis`; RuntimeFailure if the file is larger than
/// memory allows. The vertex order is the file's for OBJ, PLY and OFF (and for glTF's
/// indexed primitives); FBX, STL and Collada come as assimp gives them, one vertex per
/// face corner (weldVertices() joins them).
ImportedMesh readMesh(const std::string& path, const MeshImportOptions& options = {});

/// readMesh() of a file's bytes held in memory (tests, fuzzing): `extension` (".ply")
/// picks the reader, `where` names the input in errors.
ImportedMesh readMeshFromMemory(std::string_view bytes, const std::string& extension, const std::string& where,
                                const MeshImportOptions& options = {});

}  // namespace trj
