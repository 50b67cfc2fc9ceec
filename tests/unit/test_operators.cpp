// Identities of the differential operators (docs/method.md section 2).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "support/meshes.hpp"
#include "trj/geometry/operators.hpp"

using namespace trj;
using namespace trj::test;

namespace {
Mesh randomMesh() { return jitter(icosphere(2), 0.08, 7); }

// L_ij = -(cot alpha_ij + cot beta_ij) / 2, L_ii = -sum_j L_ij: the classic formula.
Eigen::MatrixXd classicCotan(const Mesh& m) {
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(m.numVertices(), m.numVertices());
  for (int f = 0; f < m.numFaces(); ++f)
    for (int k = 0; k < 3; ++k) {
      int i = m.F(f, k), j = m.F(f, (k + 1) % 3), o = m.F(f, (k + 2) % 3);
      Eigen::Vector3d a = m.V.row(i) - m.V.row(o), b = m.V.row(j) - m.V.row(o);
      double cot = a.dot(b) / a.cross(b).norm();
      L(i, j) -= 0.5 * cot;
      L(j, i) -= 0.5 * cot;
      L(i, i) += 0.5 * cot;
      L(j, j) += 0.5 * cot;
    }
  return L;
}
}  // namespace

TEST(Operators, LaplacianIsSymmetricPsdWithZeroRowSums) {
  Mesh m = randomMesh();
  Eigen::MatrixXd L = cotanLaplacian(m.V, m.F);
  EXPECT_LT((L - L.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(L.rowwise().sum().cwiseAbs().maxCoeff(), 1e-10);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(L);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-10);
  // Exactly one zero eigenvalue on a connected mesh.
  EXPECT_LT(std::abs(es.eigenvalues()[0]), 1e-10);
  EXPECT_GT(es.eigenvalues()[1], 1e-6);
}

TEST(Operators, LaplacianMatchesClassicCotanFormula) {
  Mesh m = randomMesh();
  Eigen::MatrixXd L = cotanLaplacian(m.V, m.F);
  Eigen::MatrixXd C = classicCotan(m);
  EXPECT_LT((L - C).cwiseAbs().maxCoeff(), 1e-10 * C.cwiseAbs().maxCoeff());
}

TEST(Operators, GradientOfLinearFieldIsItsTangentialPart) {
  Mesh m = randomMesh();
  Eigen::Vector3d a(0.3, -1.2, 2.0);
  Eigen::VectorXd u = m.V * a;
  Eigen::VectorXd g = gradientOperator(m.V, m.F) * u;
  auto N = faceNormals(m.V, m.F);
  for (int f = 0; f < m.numFaces(); ++f) {
    Eigen::Vector3d n = N.row(f).transpose();
    Eigen::Vector3d expected = a - a.dot(n) * n;
    EXPECT_LT((g.segment<3>(3 * f) - expected).norm(), 1e-10) << "face " << f;
  }
  // On a planar mesh the gradient is the field's own gradient.
  Mesh p = grid(6);
  Eigen::Vector3d b(1.5, -0.5, 0.0);
  Eigen::VectorXd gp = gradientOperator(p.V, p.F) * (p.V * b);
  for (int f = 0; f < p.numFaces(); ++f) EXPECT_LT((gp.segment<3>(3 * f) - b).norm(), 1e-12);
}

TEST(Operators, GradientOfConstantIsZero) {
  Mesh m = randomMesh();
  Eigen::VectorXd g = gradientOperator(m.V, m.F) * Eigen::VectorXd::Constant(m.numVertices(), 4.2);
  EXPECT_LT(g.cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Operators, RestJacobiansAreTangentProjectors) {
  Mesh m = randomMesh();
  FaceMatrices J = jacobians(gradientOperator(m.V, m.F), m.V);
  FaceMatrices J0 = restJacobians(m.V, m.F);
  EXPECT_LT((J - J0).cwiseAbs().maxCoeff(), 1e-10);
  auto N = faceNormals(m.V, m.F);
  for (int f = 0; f < m.numFaces(); ++f) {
    Eigen::Matrix3d P = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(J0.row(f).data());
    Eigen::Vector3d n = N.row(f).transpose();
    EXPECT_LT((P * n).norm(), 1e-12);
    EXPECT_LT((P * P - P).norm(), 1e-12);
  }
}

TEST(Operators, JacobiansOfAnAffineMapAreTheMapTimesTheProjector) {
  Mesh m = randomMesh();
  Eigen::Matrix3d A;
  A << 1.2, 0.3, -0.1, 0.0, 0.8, 0.5, 0.2, -0.4, 1.1;
  Vertices X = (m.V * A.transpose()).rowwise() + Eigen::RowVector3d(0.5, -2, 3);
  FaceMatrices J = jacobians(gradientOperator(m.V, m.F), X);
  FaceMatrices J0 = restJacobians(m.V, m.F);
  for (int f = 0; f < m.numFaces(); ++f) {
    Eigen::Matrix3d Jf = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(J.row(f).data());
    Eigen::Matrix3d P = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(J0.row(f).data());
    EXPECT_LT((Jf - A * P).norm(), 1e-10);
  }
}

TEST(Operators, RotationAndScaleTransformTheOperators) {
  Mesh m = randomMesh();
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const double s = 2.5;
  Mesh r = m;
  r.V = s * (m.V * R.transpose());
  Eigen::MatrixXd G = gradientOperator(m.V, m.F), Gr = gradientOperator(r.V, r.F);
  // Gradients rotate with the mesh and scale by 1/s.
  for (int f = 0; f < m.numFaces(); ++f)
    EXPECT_LT((Gr.middleRows(3 * f, 3) - R * G.middleRows(3 * f, 3) / s).cwiseAbs().maxCoeff(), 1e-10);
  // Areas scale by s^2; the cotangent Laplacian is invariant under both.
  EXPECT_LT((faceAreas(r.V, r.F) - s * s * faceAreas(m.V, m.F)).cwiseAbs().maxCoeff(), 1e-12);
  Eigen::MatrixXd L = cotanLaplacian(m.V, m.F), Lr = cotanLaplacian(r.V, r.F);
  EXPECT_LT((L - Lr).cwiseAbs().maxCoeff(), 1e-10);
  // Normals rotate; rest Jacobians become R P R^T.
  auto N = faceNormals(m.V, m.F), Nr = faceNormals(r.V, r.F);
  EXPECT_LT((Nr - N * R.transpose()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Operators, LumpedAreasSumToSurfaceArea) {
  Mesh m = randomMesh();
  EXPECT_NEAR(lumpedVertexAreas(m.V, m.F).sum(), faceAreas(m.V, m.F).sum(), 1e-12);
  // A unit icosphere's area approaches 4 pi from below.
  Mesh s = icosphere(4);
  double area = faceAreas(s.V, s.F).sum();
  EXPECT_LT(area, 4 * M_PI);
  EXPECT_GT(area, 0.99 * 4 * M_PI);
}

TEST(Operators, PoissonRhsIsGtMJ) {
  Mesh m = randomMesh();
  SparseMatrixd G = gradientOperator(m.V, m.F);
  Eigen::VectorXd M = faceMassDiagonal(m.V, m.F);
  FaceMatrices J = jacobians(G, deform(m.V));
  auto b = poissonRhs(G, M, J);
  // Column d of b = G^T M (column d of GX) when J = jacobians(G, X).
  Eigen::MatrixXd GX = G * deform(m.V);
  Eigen::MatrixXd expected = Eigen::MatrixXd(G.transpose()) * M.asDiagonal() * GX;
  EXPECT_LT((Eigen::MatrixXd(b) - expected).cwiseAbs().maxCoeff(), 1e-10);
}
