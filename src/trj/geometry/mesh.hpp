// The triangle mesh every part of trj passes around.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace trj {

/// #V by 3 vertex positions (double, the unit of the source: metres for bodies).
using Vertices = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// #F by 3 vertex indices per triangle, counter-clockwise seen from outside.
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

/// A triangle mesh: positions and faces. Plain data; validity is checked by
/// `inspectMesh` (mesh_info.hpp) and enforced where an algorithm needs it.
struct Mesh {
  Vertices V;  ///< #V by 3
  Faces F;     ///< #F by 3, indices into V

  int numVertices() const { return int(V.rows()); }
  int numFaces() const { return int(F.rows()); }
};

/// A mesh of flat arrays, as the text readers collect them: x, y, z per vertex and
/// three indices per triangle.
inline Mesh meshFromFlat(const std::vector<double>& V, const std::vector<int>& F) {
  Mesh m;
  m.V = Eigen::Map<const Vertices>(V.data(), Eigen::Index(V.size() / 3), 3);
  m.F = Eigen::Map<const Faces>(F.data(), Eigen::Index(F.size() / 3), 3);
  return m;
}

/// Appends polygon `corners`, fanned into triangles (c0 c1 c2, c0 c2 c3, ...), to the
/// flat triangle list `F`; fewer than 3 corners add nothing.
inline void appendFan(std::vector<int>& F, const std::vector<int>& corners) {
  for (size_t j = 1; j + 1 < corners.size(); ++j) F.insert(F.end(), {corners[0], corners[j], corners[j + 1]});
}

}  // namespace trj
