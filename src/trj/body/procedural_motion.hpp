// Built-in procedural motions on the SMPL 24-joint tree, so that trj can generate
// training data and run every test without AMASS (which is licence-restricted).
//
// Conventions (those of SMPL's rest pose): Y up, the character faces +Z, its left is
// +X; joint angles are axis-angle relative to the parent (SMPL's T-pose is all zero).
// The ground is the plane of the soles in the rest pose: trans = 0 is standing in
// the T-pose, trans.y is the root's height change from there (negative when the knees
// bend), trans.xz its travel in metres. Walk and run travel along +Z, jump and hop go
// up and land (and may travel forward a little), the others stay roughly in place.
//
// Limbs follow smooth periodic functions (sums of sinusoids and raised-cosine
// windows with per-joint phase offsets); knees only flex (positive rotation about
// their X axis), elbows only flex (about -Y on the left, +Y on the right). Walk, run
// and punch plan their feet on the ground of the reference body
// (proceduralReferenceBody): footprints, a swing arc, rolling over heel and ball,
// and two-link inverse kinematics for hip and knee, so a stance foot does not slide.
// The other motions put the lowest of the reference body's six sole points on the
// ground (a soft minimum, smooth when the lowest point changes) plus a flight
// height. Measured on the reference body: the soles dip at most 2-4 mm below the
// ground (up to 12 mm while fading into the rest pose) and never slide more than
// about 1 mm a frame in walking. Real bodies' feet differ by their shape, so expect
// a few centimetres of contact error on an SMPL mesh.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "trj/body/motion.hpp"

namespace trj {

struct ProceduralMotionOptions {
  int frames = 120;            ///< frames of activity (>= 1)
  double fps = 30.0;           ///< frames per second (> 0)
  uint64_t seed = 0;           ///< the subject: speed, amplitudes, style and starting
                               ///< phase are drawn from it (deterministically)
  double variation = 1.0;      ///< scale of the per-subject variation in [0, 2]: 0 = the mean
                               ///< subject, 1 = speed +-15 %, amplitudes +-20-35 %, ...
  int hold_frames = 0;         ///< frames appended after the activity, in which the motion
                               ///< fades into the rest pose (T-pose standing on the ground)
                               ///< and then holds it exactly
  double ease_seconds = 0.4;   ///< duration of that fade (shortened to fit hold_frames,
                               ///< so the last frame is always the rest pose)
};

/// "walk", "run", "jump", "jumping_jacks", "punch", "hop", "dance".
std::vector<std::string> proceduralMotionNames();

/// A procedural motion on smplSkeleton(): frames + hold_frames frames at options.fps;
/// poses N x 72 (joints 22/23, the hands, stay zero), trans N x 3 in metres (see the
/// file comment), betas empty (the body shape is chosen by the caller), category and
/// name = `name`. Throws InputError for an unknown name (the message lists the valid
/// ones) or invalid options (frames < 1, fps <= 0, hold_frames < 0, ease_seconds < 0,
/// variation outside [0, 2]).
Motion makeProceduralMotion(const std::string& name, const ProceduralMotionOptions& options = {});

/// The body the motions are built for: SMPL-like rest joints of an adult about 1.74 m
/// tall (sole to crown), and six sole points (left heel, ball, toe, right heel, ball,
/// toe) that the vertical translation keeps on or above the ground.
struct ProceduralReferenceBody {
  RowMatrixXd joints;             ///< 24 x 3 rest joint positions, metres
  RowMatrixXd sole_points;        ///< 6 x 3 rest positions, metres
  std::vector<int> sole_joints;   ///< the joint each sole point moves with
  double ground_y = 0;            ///< rest height of the soles (the lowest sole point)
};
const ProceduralReferenceBody& proceduralReferenceBody();

/// Root translations (N x 3, metres) that keep a pose sequence standing on the
/// ground: y lifts or lowers the root so that the lowest contact point of the
/// reference body (the six sole points and the front of the knees, so kneeling
/// rests on a knee) is at the rest pose's ground (a soft minimum with temperature
/// `softness` metres, smooth when the lowest point changes); x = z = 0.
/// poses: N x 72 local axis-angle on smplSkeleton(), the root's own rotation included.
RowMatrixXd groundedTranslation(const RowMatrixXd& poses, double softness = 0.004);

}  // namespace trj
