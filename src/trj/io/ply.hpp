// PLY meshes (ascii, binary little- and big-endian), read by trj itself: assimp's PLY
// reader hangs, aborts or allocates tens of gigabytes on malformed files (found by
// fuzzing, docs/fuzzing.md), and PLY is simple enough to read exactly. Only the
// vertex positions (element "vertex", properties x, y, z of any numeric type) and the
// faces (element "face", a list property vertex_indices or vertex_index) are used;
// every other element and property is read past. Polygons are fanned into triangles.
#pragma once

#include <string>
#include <string_view>

#include "trj/geometry/mesh.hpp"

namespace trj {

/// Parses a PLY file's bytes; `where` names it in errors. Throws InputError naming it
/// (and the header line, or the element and entry) for: a malformed header, counts the
/// file cannot hold, data that ends early or does not parse, a non-finite coordinate, a
/// face index out of range, no vertices or no faces with three corners or more.
Mesh parsePly(std::string_view bytes, const std::string& where);

}  // namespace trj
