// Pose-space coverage: motions that reach every joint's anatomical range, so that a
// model trained on them follows poses its named training motions never contain
// (arms overhead or across the body, deep knee bends, kneels and squats, trunk
// bends and twists, head turns, asymmetric and combined poses).
//
// The ranges are written down once, in jointRanges() (pose_coverage.cpp, and the
// table in docs/motions.md): per joint group of the SMPL tree, each anatomical
// degree of freedom with its limits in degrees, in the conventions of
// body/anatomy.hpp. Three kinds of motion use them:
//  - "coverage": smooth random motion. Key poses every 0.5-1.5 s (scaled by a
//    per-sequence tempo) are drawn from the ranges: the rest pose (12 %), a
//    template (kneel, squat, lunge, sit, leg raise, arms overhead, arms across,
//    reach up, trunk bends and twists, head turns: 30 %) with jitter and random
//    arms, or a random pose in which each joint group either keeps its last value
//    or takes a new one drawn uniformly within its limits; each degree of freedom
//    moves through its key values along a monotone cubic (C1, never overshooting a
//    key, so never leaving the limits). The sequence starts at rest.
//  - "sweep_<group>" (sweep_spine, sweep_neck, sweep_head, sweep_hip, ...): one joint group's
//    degrees of freedom, one after another, from rest to the lower limit, to the
//    upper limit and back (left side, then right side), the rest of the body at rest.
//  - "identity": the rest pose held still.
// Every one stands on the ground (groundedTranslation), with no travel, on
// smplSkeleton() (N x 72 poses).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "trj/body/motion.hpp"

namespace trj {

/// One anatomical degree of freedom of a joint group, degrees.
struct DofRange {
  std::string name;  ///< "flex", "abduct", ...
  double lo = 0, hi = 0;
};

/// A joint group: one joint per side (hip, knee, ... listed once, applied to both
/// sides), or several joints sharing one set of angles (the spine's three joints).
struct JointRange {
  std::string name;              ///< "hip", "spine", ...
  bool sided = false;            ///< a left and a right copy (SMPL's left_/right_ joints)
  std::vector<std::string> joints;  ///< SMPL joint names it drives (left side for sided groups)
  std::vector<DofRange> dofs;
};

/// The ranges of every joint group (the table of docs/motions.md).
const std::vector<JointRange>& jointRanges();

/// Total degrees of freedom, counting sided groups twice.
int coverageDofCount();

/// Local rotations (72 axis-angle values) of one set of anatomical angles:
/// `angles` holds, for every group of jointRanges() in order, its degrees of freedom
/// in radians (sided groups: left first, then right). Size coverageDofCount().
Eigen::VectorXd anatomicalPose(const Eigen::VectorXd& angles);

/// The shoulder's azimuth (anatomy::shoulderDirRot's `azim`, radians) for its
/// `elevate` and `forward` angles: `forward` itself in front of the shoulder line;
/// behind it, `forward` times (1 + 3.5 sin^2(elevate)) / 3 for a lowered arm, so that
/// the range's -120 degrees mean -40 for a level arm and -180 for one straight down.
double shoulderAzimuth(double elevate, double forward);

struct CoverageOptions {
  int frames = 192;       ///< coverage: frames (>= 2); identity: frames; sweeps: ignored
  double fps = 30.0;      ///< frames per second (> 0)
  uint64_t seed = 0;      ///< coverage: key poses and tempo
  double tempo = 1.0;     ///< coverage: speed factor (> 0); sweeps: speed factor
};

/// "sweep_<group>" for every group of jointRanges() ("sweep_spine", "sweep_hip", ...).
std::vector<std::string> sweepNames();

/// "coverage", "identity" or a sweep name. Throws InputError for an unknown name
/// (listing the valid ones) or invalid options.
Motion makeCoverageMotion(const std::string& name, const CoverageOptions& options = {});

/// Every built-in motion: the procedural ones (procedural_motion.hpp), then
/// "coverage", "identity" and the sweeps.
std::vector<std::string> builtinMotionNames();
bool isBuiltinMotion(const std::string& name);

/// A built-in motion by name. `frames` is the activity's length (sweeps set their
/// own), `seed` the subject's style or the coverage draw, `variation` and
/// `hold_frames` apply to the procedural motions only. Throws InputError for an
/// unknown name (listing the valid ones).
Motion makeBuiltinMotion(const std::string& name, int frames, double fps, uint64_t seed, double variation = 1.0,
                         int hold_frames = 0);

}  // namespace trj
