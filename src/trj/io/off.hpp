// OFF meshes (Geomview's Object File Format, text), read by trj itself: assimp's OFF
// reader crashes on some malformed files (found by fuzzing, docs/fuzzing.md). The
// header keyword may carry the ST, C, N, 4 prefixes (extra columns per vertex, which
// are read past); the counts may follow it on its line; '#' starts a comment.
// Polygons are fanned into triangles; a face's colour columns are ignored.
#pragma once

#include <string>
#include <string_view>

#include "trj/geometry/mesh.hpp"

namespace trj {

/// Parses an OFF file's text; `where` names it in errors. Throws InputError naming it
/// and the line for: a missing header or counts, counts the file cannot hold, a line
/// that does not parse, a non-finite coordinate, a face index out of range, no
/// vertices or no faces with three corners or more.
Mesh parseOff(std::string_view text, const std::string& where);

}  // namespace trj
