// Wavefront OBJ meshes: read (tinyobjloader; polygons are fan-triangulated by it)
// and write. Only positions and faces are used; normals, texture coordinates and
// materials are ignored on read and not written.
#pragma once

#include <string>

#include "trj/geometry/mesh.hpp"

namespace trj {

/// Reads `path`. Throws InputError naming the file (and the line where the
/// problem is) for: a missing or unreadable file, a binary file, a file with no
/// vertices or no faces, a face index out of range, a non-numeric or non-finite
/// coordinate. Faces with fewer than 3 corners are rejected; polygons are
/// triangulated. Does not repair: see repairMesh().
Mesh readObj(const std::string& path);

/// readObj() of an OBJ file's text held in memory; `where` names it in errors.
Mesh parseObj(std::string text, const std::string& where);

/// Writes `mesh` atomically (1-based indices, "%.9g" coordinates). `header` lines
/// are written as comments at the top.
void writeObj(const std::string& path, const Mesh& mesh, const std::string& header = "");
/// The OBJ text of `mesh`, as writeObj writes it.
std::string objText(const Mesh& mesh, const std::string& header = "");

}  // namespace trj
