// The Poisson solve that integrates per-face Jacobians into vertex positions
// (docs/method.md section 2, paper eq. 2):  X* = argmin sum_f A_f |(G X)_f - J_f|^2,
// i.e. L X = G^T M J with L = G^T M G.
//
// L is singular (one constant per connected component), so one vertex per
// component is pinned (its row and column dropped); the solution is then centred
// so that each component's vertex mean is zero. Callers add the translation they
// want (the rest mesh's centroid at inference, the ground truth's in a loss).
// The factorisation (sparse LDL^T in double) is computed once per topology and
// reused for every frame, coordinate, forward and adjoint solve.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "trj/geometry/mesh.hpp"
#include "trj/geometry/operators.hpp"
#include "trj/geometry/topology.hpp"

namespace trj {

class PoissonSolver {
 public:
  /// Factors the system of the rest mesh. Non-manifold edges, holes and several
  /// components are fine. Throws InputError(`where`) if the mesh has non-finite
  /// coordinates, no faces, or degenerate faces (area below
  /// degenerateAreaThreshold(); run repairMesh() first), and RuntimeFailure if the
  /// factorisation fails.
  explicit PoissonSolver(const Mesh& rest, const std::string& where = "mesh");
  ~PoissonSolver();
  PoissonSolver(const PoissonSolver&) = delete;
  PoissonSolver& operator=(const PoissonSolver&) = delete;

  int numVertices() const { return numVertices_; }
  int numFaces() const { return numFaces_; }
  const Components& components() const { return components_; }
  const SparseMatrixd& gradient() const { return G_; }       ///< 3F x V
  const Eigen::VectorXd& massDiagonal() const { return M_; }  ///< 3F

  /// Forward solve of T frames at once. `J`: T * F * 9 doubles, frame-major, each
  /// face's 3x3 row-major (J[d][c] = dx_d/dp_c). `X` (output): T * V * 3 doubles,
  /// each component centred. Throws RuntimeFailure if the result is not finite.
  void solve(const double* J, int frames, double* X) const;
  /// Adjoint of solve(): given dLoss/dX (T * V * 3), writes dLoss/dJ (T * F * 9).
  void solveAdjoint(const double* gradX, int frames, double* gradJ) const;

  /// One frame, Eigen in and out: #F by 9 -> #V by 3 (centred per component).
  Vertices solve(const FaceMatrices& J) const;

  /// Adds to X (#V by 3) the translation per component that gives each component
  /// the vertex mean it has in `reference` (#V by 3).
  void translateToReference(Vertices& X, const Vertices& reference) const;
  /// Subtracts each component's vertex mean from X (#V by 3), in place.
  void centre(double* X) const;

 private:
  struct Factor;
  int numVertices_ = 0, numFaces_ = 0;
  Components components_;
  SparseMatrixd G_;
  Eigen::VectorXd M_;
  SparseMatrixd A_;               ///< (V - C) x 3F: R G^T M, R drops the pinned rows
  std::vector<int> reducedIndex_; ///< V: index among unpinned vertices, -1 if pinned
  std::unique_ptr<Factor> factor_;
};

}  // namespace trj
