// Differential operators on a triangle mesh (docs/method.md section 2; libigl's
// conventions for shapes). All take positions V (#V by 3) and faces F (#F by 3).
// None of them check the mesh: degenerate faces (zero area) give infinite
// entries. Callers validate with inspectMesh() or go through PoissonSolver,
// which refuses such meshes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Sparse>

#include "trj/geometry/mesh.hpp"

namespace trj {

using SparseMatrixd = Eigen::SparseMatrix<double>;
/// #F by 9: per-face 3x3 matrices flattened row-major, entry 3d + c = J[d][c].
using FaceMatrices = Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>;

/// #F face areas (units of V squared).
Eigen::VectorXd faceAreas(const Vertices& V, const Faces& F);
/// #F by 3 unit normals, right-handed for counter-clockwise faces.
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> faceNormals(const Vertices& V,
                                                                     const Faces& F);
/// #V by 3 area-weighted unit vertex normals (zero for unreferenced vertices).
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> vertexNormals(const Vertices& V,
                                                                       const Faces& F);
/// #F by 3 face centroids.
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> faceCentroids(const Vertices& V,
                                                                       const Faces& F);

/// Gradient operator G, sparse 3#F by #V (units 1/length). For a per-vertex scalar
/// u, (G u)[3f + c] is component c of the (constant) gradient of u on face f:
/// sum over the face's vertices v of u_v (n x e_v) / (2 A), e_v the edge opposite v
/// taken counter-clockwise.
SparseMatrixd gradientOperator(const Vertices& V, const Faces& F);

/// Diagonal of the face mass matrix M, 3#F: the area of face f repeated for rows
/// 3f, 3f+1, 3f+2 (so that G^T M G is the cotangent Laplacian).
Eigen::VectorXd faceMassDiagonal(const Vertices& V, const Faces& F);

/// Cotangent Laplacian L = G^T M G, #V by #V, symmetric positive semi-definite with
/// rows summing to zero (the sign convention of a stiffness matrix: positive diagonal).
SparseMatrixd cotanLaplacian(const Vertices& V, const Faces& F);

/// Lumped (barycentric) vertex areas: a third of the area of each incident face, #V.
Eigen::VectorXd lumpedVertexAreas(const Vertices& V, const Faces& F);

/// Per-face Jacobians of the map from the rest mesh (whose operator is G) to the
/// positions X (#V by 3): J_f[d][c] = d x_d / d p_c = (G X)[3f + c, d]. #F by 9.
FaceMatrices jacobians(const SparseMatrixd& G, const Vertices& X);

/// The rest mesh's own Jacobians, I - n n^T per face (the tangent projector). #F by 9.
FaceMatrices restJacobians(const Vertices& V, const Faces& F);

/// Right-hand side of the Poisson system, G^T M J, as #V by 3 (column d from the
/// rows J[d][*] of every face). J is #F by 9 as in jacobians().
Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> poissonRhs(
    const SparseMatrixd& G, const Eigen::VectorXd& massDiagonal, const FaceMatrices& J);

}  // namespace trj
