#include "trj/body/capture_noise.hpp"

#include <cmath>

#include "trj/body/rotation.hpp"
#include "trj/core/random.hpp"

namespace trj {

Motion withCaptureNoise(const Motion& motion, const CaptureNoise& noise, uint64_t seed) {
  if (!noise.enabled()) return motion;
  Motion m = motion;
  Rng rng(seed * 0x9E3779B97F4A7C15ULL + 0xC0FFEEULL);
  const double sr = noise.rotation_deg * M_PI / 180.0, st = noise.translation_mm * 1e-3;
  for (int f = 0; f < m.numFrames(); ++f) {
    for (int j = 0; j < m.numJoints(); ++j) {
      const Eigen::Vector3d e(rng.normal(), rng.normal(), rng.normal());
      if (sr == 0) continue;
      const Eigen::Vector3d aa = m.poses.block<1, 3>(f, 3 * j).transpose();
      m.poses.block<1, 3>(f, 3 * j) =
          matrixToAxisAngle(axisAngleToMatrix(aa) * axisAngleToMatrix(sr * e)).transpose();
    }
    const Eigen::Vector3d t(rng.normal(), rng.normal(), rng.normal());
    if (m.trans.rows() == m.numFrames()) m.trans.row(f) += st * t.transpose();
  }
  return m;
}

}  // namespace trj
