// Welding coincident vertices. Exporters split a surface's vertices wherever a
// per-corner attribute changes: along UV seams, at hard edges, at material borders
// (OBJ's v/vt pairs, FBX's per-polygon-vertex layers, every corner in STL). Split
// vertices make the surface several components for the operators, and the Poisson
// solve then moves the pieces apart. Welding joins them before the operators are
// built; the caller maps results back to the input's vertices (weld.map).
#pragma once

#include <vector>

#include "trj/geometry/mesh.hpp"

namespace trj {

struct Weld {
  Mesh mesh;             ///< the welded mesh: one vertex per group, faces re-indexed
  std::vector<int> map;  ///< per input vertex: its vertex in `mesh`, #V_input
  int merged = 0;        ///< input vertices joined to an earlier one (#V_input - #V_welded)
  double tolerance = 0;  ///< the absolute distance used, in the mesh's units
};

/// Joins every vertex to the first (lowest-index) vertex within `relativeTolerance`
/// times the bounding-box diagonal of it (not transitively: a chain of close
/// vertices longer than the tolerance is not collapsed into one). Welded vertices
/// take the position of that first vertex; the welded mesh lists the kept vertices
/// in input order. Faces keep their order; a face welding makes degenerate (two
/// corners joined) is kept too, for repairMesh() to drop. `relativeTolerance` 0
/// joins exact duplicates only. O(#V) expected (a hash grid of cells the tolerance
/// wide). Throws std::invalid_argument if `relativeTolerance` is negative or not finite.
Weld weldVertices(const Mesh& mesh, double relativeTolerance);

}  // namespace trj
