// Rotation conversions: round trips between axis-angle, matrices, quaternions and
// Euler angles in all six orders, including near the singular cases.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "trj/body/rotation.hpp"

using namespace trj;

namespace {

const char* kOrders[] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};

Eigen::Matrix3d basic(char axis, double a) {
  int i = axis - 'X';
  return Eigen::AngleAxisd(a, Eigen::Vector3d::Unit(i)).toRotationMatrix();
}

Eigen::Vector3d randomUnit(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, M_PI);
  return Eigen::AngleAxisd(u(rng), randomUnit(rng)).toRotationMatrix();
}

/// `n` random axis-angle vectors with angles below pi (where the axis-angle of a
/// rotation is unique), drawn from `seed`.
std::vector<Eigen::Vector3d> randomAxisAngles(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, M_PI - 1e-6);
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < n; ++i) out.push_back(randomUnit(rng) * u(rng));
  return out;
}

double rotationDefect(const Eigen::Matrix3d& R) {
  return std::max((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), std::abs(R.determinant() - 1));
}

}  // namespace

TEST(Rotation, AxisAngleMatrixRoundTrip) {
  for (const Eigen::Vector3d& aa : randomAxisAngles(1, 500)) {
    Eigen::Matrix3d R = axisAngleToMatrix(aa);
    EXPECT_LT(rotationDefect(R), 1e-12);
    EXPECT_LT((matrixToAxisAngle(R) - aa).norm(), 1e-9) << aa.transpose();
    EXPECT_LT((R * aa - aa).norm(), 1e-12);  // the axis is fixed
  }
}

TEST(Rotation, AxisAngleSmallAndNearPi) {
  std::mt19937 rng(2);
  for (double angle : {0.0, 1e-15, 1e-12, 1e-9, 1e-6, 1e-3}) {
    Eigen::Vector3d aa = randomUnit(rng) * angle;
    Eigen::Matrix3d R = axisAngleToMatrix(aa);
    EXPECT_LT(rotationDefect(R), 1e-12);
    Eigen::Matrix3d expected = Eigen::AngleAxisd(angle, aa.norm() > 0 ? aa.normalized() : Eigen::Vector3d::UnitX())
                                   .toRotationMatrix();
    EXPECT_LT((R - expected).norm(), 1e-15 + 1e-12 * angle);
    EXPECT_LT((matrixToAxisAngle(R) - aa).norm(), 1e-15 + 1e-9 * angle) << angle;
  }
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    Eigen::Vector3d axis = randomUnit(rng);
    Eigen::Vector3d aa = axis * (M_PI - eps);
    Eigen::Vector3d back = matrixToAxisAngle(axisAngleToMatrix(aa));
    EXPECT_LE(back.norm(), M_PI + 1e-12);
    EXPECT_LT((axisAngleToMatrix(back) - axisAngleToMatrix(aa)).norm(), 1e-9);
    EXPECT_LT((back - aa).norm(), 1e-6) << eps;
  }
  // Exactly pi: the axis is defined up to sign, the rotation is not.
  Eigen::Vector3d aa = Eigen::Vector3d(1, 2, 2).normalized() * M_PI;
  Eigen::Vector3d back = matrixToAxisAngle(axisAngleToMatrix(aa));
  EXPECT_NEAR(back.norm(), M_PI, 1e-9);
  EXPECT_LT((axisAngleToMatrix(back) - axisAngleToMatrix(aa)).norm(), 1e-9);
}

TEST(Rotation, QuaternionAgreesWithMatrix) {
  for (const Eigen::Vector3d& aa : randomAxisAngles(3, 200)) {
    Eigen::Quaterniond q = axisAngleToQuaternion(aa);
    EXPECT_NEAR(q.norm(), 1.0, 1e-14);
    EXPECT_LT((q.toRotationMatrix() - axisAngleToMatrix(aa)).norm(), 1e-12);
    EXPECT_LT((quaternionToAxisAngle(q) - aa).norm(), 1e-9);
    // q and -q are the same rotation.
    Eigen::Quaterniond negated(-q.w(), -q.x(), -q.y(), -q.z());
    EXPECT_LT((quaternionToAxisAngle(negated) - aa).norm(), 1e-9);
  }
  EXPECT_LT(quaternionToAxisAngle(Eigen::Quaterniond::Identity()).norm(), 1e-15);
  // Composition: matrices multiply as quaternions do.
  Eigen::Vector3d a(0.3, -0.2, 0.9), b(-1.1, 0.4, 0.2);
  Eigen::Matrix3d Rab = axisAngleToMatrix(a) * axisAngleToMatrix(b);
  Eigen::Quaterniond qab = axisAngleToQuaternion(a) * axisAngleToQuaternion(b);
  EXPECT_LT((Rab - qab.toRotationMatrix()).norm(), 1e-12);
}

TEST(Rotation, EulerIsTheProductInTheGivenOrder) {
  Eigen::Vector3d a(0.4, -1.1, 2.3);
  for (const char* order : kOrders) {
    Eigen::Matrix3d expected = basic(order[0], a[0]) * basic(order[1], a[1]) * basic(order[2], a[2]);
    EXPECT_LT((eulerToMatrix(a, order) - expected).norm(), 1e-14) << order;
    std::string lower(order);
    for (char& c : lower) c = char(std::tolower(c));
    EXPECT_LT((eulerToMatrix(a, lower) - expected).norm(), 1e-14) << lower;
  }
}

TEST(Rotation, EulerRoundTripAllOrders) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> outer(-M_PI + 1e-6, M_PI - 1e-6), middle(-M_PI / 2 + 1e-3, M_PI / 2 - 1e-3);
  for (const char* order : kOrders) {
    for (int i = 0; i < 300; ++i) {
      // Angles -> matrix -> the same angles (unique while the middle angle is inside).
      Eigen::Vector3d a(outer(rng), middle(rng), outer(rng));
      Eigen::Vector3d back = matrixToEuler(eulerToMatrix(a, order), order);
      EXPECT_LT((back - a).norm(), 1e-9) << order << " " << a.transpose() << " -> " << back.transpose();
      // Matrix -> angles -> the same matrix, with the middle angle in range.
      Eigen::Matrix3d R = randomRotation(rng);
      Eigen::Vector3d e = matrixToEuler(R, order);
      EXPECT_LE(std::abs(e[1]), M_PI / 2 + 1e-12);
      EXPECT_LE(std::abs(e[0]), M_PI + 1e-12);
      EXPECT_LE(std::abs(e[2]), M_PI + 1e-12);
      EXPECT_LT((eulerToMatrix(e, order) - R).norm(), 1e-12) << order;
    }
  }
}

TEST(Rotation, EulerNearGimbalLock) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> outer(-M_PI, M_PI);
  for (const char* order : kOrders) {
    for (double sign : {-1.0, 1.0}) {
      for (double eps : {0.0, 1e-15, 1e-12, 1e-9, 1e-7, 1e-5}) {
        for (int i = 0; i < 20; ++i) {
          Eigen::Vector3d a(outer(rng), sign * (M_PI / 2 - eps), outer(rng));
          Eigen::Matrix3d R = eulerToMatrix(a, order);
          Eigen::Vector3d e = matrixToEuler(R, order);
          EXPECT_LT((eulerToMatrix(e, order) - R).norm(), 1e-9) << order << " eps " << eps;
          EXPECT_NEAR(e[1], a[1], 1e-6) << order << " eps " << eps;
        }
      }
      // Exactly locked: the first angle takes the whole rotation.
      Eigen::Vector3d a(0.7, sign * M_PI / 2, -0.4);
      Eigen::Vector3d e = matrixToEuler(eulerToMatrix(a, order), order);
      EXPECT_EQ(e[2], 0.0) << order;
      EXPECT_LT((eulerToMatrix(e, order) - eulerToMatrix(a, order)).norm(), 1e-12) << order;
    }
  }
}

TEST(Rotation, EulerRejectsBadOrders) {
  for (const char* bad : {"XYX", "XY", "XYZW", "ABC", ""})
    EXPECT_THROW(eulerToMatrix(Eigen::Vector3d::Zero(), bad), std::invalid_argument) << bad;
  EXPECT_THROW(matrixToEuler(Eigen::Matrix3d::Identity(), "ZZY"), std::invalid_argument);
}

TEST(Rotation, Orthonormalize) {
  std::mt19937 rng(6);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 100; ++i) {
    Eigen::Matrix3d R = randomRotation(rng);
    EXPECT_LT((orthonormalize(R) - R).norm(), 1e-12);
    EXPECT_LT((orthonormalize(2.5 * R) - R).norm(), 1e-12);  // scale-invariant
    Eigen::Matrix3d noise;
    for (int k = 0; k < 9; ++k) noise(k / 3, k % 3) = 1e-4 * n(rng);
    Eigen::Matrix3d Q = orthonormalize(R + noise);
    EXPECT_LT(rotationDefect(Q), 1e-12);
    EXPECT_LT((Q - R).norm(), 1e-3);
    // The nearest rotation is at least as close as R itself.
    EXPECT_LE((Q - (R + noise)).norm(), (R - (R + noise)).norm() + 1e-15);
  }
  // A reflection comes back as a proper rotation.
  Eigen::Matrix3d F = Eigen::Vector3d(1, 1, -1).asDiagonal();
  EXPECT_LT(rotationDefect(orthonormalize(F)), 1e-12);
}
