// Capture-like noise: none changes nothing; the draws are reproducible by seed and
// have the standard deviations asked for.
#include <gtest/gtest.h>

#include <cmath>

#include "trj/body/capture_noise.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/rotation.hpp"

using namespace trj;

namespace {
Motion walk(int frames) {
  ProceduralMotionOptions o;
  o.frames = frames;
  o.seed = 3;
  return makeProceduralMotion("walk", o);
}
}  // namespace

TEST(CaptureNoise, NoneLeavesTheMotionAsItIs) {
  const Motion m = walk(40);
  const Motion n = withCaptureNoise(m, {}, 7);
  EXPECT_EQ(n.poses, m.poses);
  EXPECT_EQ(n.trans, m.trans);
}

TEST(CaptureNoise, IsReproducibleBySeedAndHasTheAskedSpread) {
  const Motion m = walk(400);
  const CaptureNoise noise{2.0, 5.0};
  const Motion a = withCaptureNoise(m, noise, 11), b = withCaptureNoise(m, noise, 11), c = withCaptureNoise(m, noise, 12);
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.trans, b.trans);
  EXPECT_NE(a.poses, c.poses);
  // The rotation composed onto each joint, R^T R', is exp(e) with e ~ N(0, (2 deg)^2 I):
  // its axis-angle components have that sd, and its mean is zero.
  double sum = 0, sumSq = 0;
  long n = 0;
  for (int f = 0; f < m.numFrames(); ++f)
    for (int j = 0; j < m.numJoints(); ++j) {
      const Eigen::Matrix3d R = axisAngleToMatrix(m.poses.block<1, 3>(f, 3 * j).transpose());
      const Eigen::Matrix3d Rn = axisAngleToMatrix(a.poses.block<1, 3>(f, 3 * j).transpose());
      const Eigen::Vector3d e = matrixToAxisAngle(R.transpose() * Rn) * 180.0 / M_PI;
      for (int k = 0; k < 3; ++k) { sum += e[k]; sumSq += e[k] * e[k]; n++; }
    }
  EXPECT_NEAR(sum / n, 0.0, 0.05);
  EXPECT_NEAR(std::sqrt(sumSq / n), 2.0, 0.05);
  const Eigen::ArrayXXd dt = (a.trans - m.trans).array() * 1000.0;  // mm
  EXPECT_NEAR(std::sqrt(dt.square().mean()), 5.0, 0.3);
  EXPECT_NEAR(dt.mean(), 0.0, 0.5);
}
