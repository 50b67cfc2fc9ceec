// AMASS motion files (Mahmood et al. 2019) and the motion operations the data
// pipeline needs: resampling, removing the global motion, changing the up axis.
//
// Axes: AMASS is Z up (the floor is z = 0, the root orientation maps the body's
// Y-up rest pose into the Z-up world). Everything downstream of loading (procedural
// motions, BVH conversions, rendering) is Y up; zUpToYUp converts.
#pragma once

#include <Eigen/Core>
#include <string>

#include "trj/body/motion.hpp"

namespace trj {

/// Reads an AMASS .npz (docs/method.md section 7) into a Motion on SMPL-H's 52-joint tree.
/// Entries:
///   poses  (N,156) SMPL-H axis-angle, or (N,165) SMPL-X: SMPL-X's joints 0-21 (body)
///          become joints 0-21, its hand joints 25-39 / 40-54 become SMPL-H's 22-36 /
///          37-51 (same finger order); jaw and eyes (22-24) are dropped. SMPL-X betas
///          keep their SMPL-X meaning, so posing them with SMPL-H is approximate.
///   trans  (N,3) metres, Z up.
///   betas  (S,) (or (1,S)), any S >= 1 (AMASS has 16).
///   mocap_framerate or mocap_frame_rate: one positive number (frames per second).
///   dmpls  (N,D), optional (AMASS SMPL-H files have D = 8).
///   gender '<U' or '|S' string, optional (default "neutral"); a string saved from
///          Python bytes, "b'male'", reads as "male".
/// Motion::name is the file name without folder and extension; category is empty.
/// Throws InputError naming the file and entry for a missing or mis-shaped entry, a
/// frame count that differs between entries, or a non-finite value.
Motion loadAmass(const std::string& path);

/// Writes `motion` as an AMASS SMPL-H .npz: poses (N,156) f8, trans (N,3), betas
/// (16 zeros if empty), dmpls (when present), mocap_framerate (0-d f8) and gender
/// ('<U'). A motion on SMPL's 24-joint tree is written in SMPL-H layout (joints
/// 0-21, zero fingers; SMPL's hand joints 22/23 are dropped). Written atomically;
/// `compressed` deflates the entries (np.savez_compressed). Throws InputError for any
/// other tree or inconsistent frame counts, RuntimeFailure if writing fails.
void saveAmass(const Motion& motion, const std::string& path, bool compressed = true);

/// The motion resampled to `targetFps`, keeping its duration (N - 1) / fps: frames
/// at times k / targetFps for k = 0 .. round(duration * targetFps) (the last one
/// clamped to the end). Joint rotations are slerped through quaternions (the
/// axis-angle result is picked continuous with its neighbours), translation and
/// dmpls interpolated linearly. Downsampling does not low-pass filter. Throws
/// InputError for a non-positive or non-finite target rate or an empty motion.
Motion resample(const Motion& motion, double targetFps);

/// The global motion of a clip: what zeroRoot removes.
struct GlobalMotion {
  RowMatrixXd root_orient;  ///< N x 3 axis-angle of the root (radians)
  RowMatrixXd trans;        ///< N x 3 root translation (metres)
};

/// The networks' training convention (docs/method.md section 4, "Global motion"): a copy
/// with the root orientation (pose columns 0:3) and the translation set to zero. When
/// `removed` is given it receives the original root orientation and translation, so
/// that restoreGlobalMotion (or retargeting) can re-apply them.
Motion zeroRoot(const Motion& motion, GlobalMotion* removed = nullptr);

/// The root orientation and translation of `motion`.
GlobalMotion extractGlobalMotion(const Motion& motion);

/// `motion` with its root orientation and translation replaced by `global`
/// (the inverse of zeroRoot). Throws InputError if the frame counts differ.
Motion restoreGlobalMotion(const Motion& motion, const GlobalMotion& global);

/// Rotates the whole motion by the world rotation `Q` (x_world' = Q x_world): the root
/// orientation becomes Q R_root and the translation Q (J_0 + trans) - J_0, where
/// `rootRest` is the rest position J_0 of the root joint of the body the motion will
/// pose (restJoints(model, betas).row(0)); with J_0 = 0 the posed meshes are rotated
/// exactly only up to the constant offset (Q - I) J_0 (about 0.3 m for SMPL).
Motion rotateMotion(const Motion& motion, const Eigen::Matrix3d& Q,
                    const Eigen::Vector3d& rootRest = Eigen::Vector3d::Zero());

/// AMASS's Z-up world to trj's Y-up one: rotateMotion with a -90 degree rotation about
/// X (z -> y, y -> -z).
Motion zUpToYUp(const Motion& motion, const Eigen::Vector3d& rootRest = Eigen::Vector3d::Zero());

/// The inverse of zUpToYUp (+90 degrees about X).
Motion yUpToZUp(const Motion& motion, const Eigen::Vector3d& rootRest = Eigen::Vector3d::Zero());

}  // namespace trj
