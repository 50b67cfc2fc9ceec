// Capture-like noise on a motion: the frame-to-frame jitter a motion-capture fit
// adds (marker noise, solver wobble), so that procedural motions can test what
// real capture tests: whether a method passes its input's jitter on, smooths it,
// or adds its own. White noise per joint and frame, composed onto each joint's
// rotation, plus white noise on the root translation; the ground truth of a
// dataset built from the noisy motion moves with it, as a capture's fitted meshes do.
#pragma once

#include <cstdint>

#include "trj/body/motion.hpp"

namespace trj {

struct CaptureNoise {
  /// Standard deviation of each axis-angle component of the random rotation
  /// composed onto every joint's rotation (root included) each frame, degrees.
  double rotation_deg = 0;
  /// Standard deviation of each component of the root translation's noise, mm.
  double translation_mm = 0;
  bool enabled() const { return rotation_deg > 0 || translation_mm > 0; }
};

/// `motion` with the noise added, drawn reproducibly (on any platform) from
/// `seed`: R_j <- R_j exp([e]_x), e ~ N(0, rotation_deg^2 I); trans += N(0,
/// translation_mm^2 I). Zero noise returns the motion unchanged.
Motion withCaptureNoise(const Motion& motion, const CaptureNoise& noise, uint64_t seed);

}  // namespace trj
