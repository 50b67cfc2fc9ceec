// Converting a BVH clip to joint angles of another tree (SMPL's 24 joints, Y up),
// through a JSON joint-name map.
//
// The two rest poses may differ (CMU's has the arms down, SMPL's is a T-pose), and
// the BVH tree may have joints the target lacks (CMU's LHipJoint, lowerneck, lhand)
// or lack joints the target has (SMPL's spine2). The conversion keeps every mapped
// bone's world direction:
//  - For each mapped target joint j (BVH joint b_j) its mapped children k are the
//    nearest mapped joints below it (unmapped target joints stay at zero rotation,
//    so they are rigid with their parent). A rest alignment C_j is the rotation
//    taking the target's rest bone directions J_k - J_j to the BVH's rest directions
//    P_bk - P_bj (one child: the smallest such rotation; several: the least-squares
//    best fit; none, or only zero-length BVH bones: C of the nearest mapped ancestor).
//  - The BVH rotation that carries those bones is W_src, the world rotation of the
//    deepest BVH joint above all of them: b_j itself, or for one child reached
//    through skipped joints (LeftWrist -> lhand -> LFingers) the last one, i.e. the
//    rotations along the chain composed.
//  - The target's global rotation is A_j = U W_src C_j (U turns the file's up axis
//    into +Y) and its local rotation A_parent^T A_j. For a bone whose BVH chain has
//    no intermediate rotating joint, A_j (J_k - J_j) is parallel to the BVH bone in
//    every frame; where chains merge (CMU's lowerback below Chest) the intermediate
//    rotation moves the child joint's position only, not the directions from there on.
//  - The root translation puts the target root where the BVH's mapped root is
//    (metres: map.scale and, by default, the ratio of leg lengths).
#pragma once

#include <string>
#include <vector>

#include "trj/body/motion.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/body/bvh_kinematics.hpp"

namespace trj {

/// A JSON joint-name map, e.g. configs/joint_maps/cmu.json:
///   { "description": "...", "scale": 0.056444, "up": "y",
///     "joints": { "pelvis": "Hips", "left_hip": ["LeftUpLeg", "LeftHip"], "spine2": null, ... } }
/// "joints" maps target joint names to a BVH joint name or a list of alternatives
/// (the first one the clip has is used; one map can serve several releases of a
/// data set); null or a missing key leaves the joint unmapped (zero rotation).
/// "scale" is metres per BVH unit; "up" is the file's up axis, "y" or "z".
struct JointMap {
  struct Entry {
    std::string target;               ///< target joint name ("left_hip")
    std::vector<std::string> bvh;     ///< candidate BVH joint names, in preference order
  };
  std::vector<Entry> joints;  ///< in file order; entries mapped to null are left out
  double scale = 1.0;         ///< metres per BVH unit
  char up = 'y';              ///< 'y' or 'z'
  std::string source;         ///< the file it came from (for error messages)
};

/// Parses a joint map from JSON text; `where` names it in errors. Throws
/// InputError("where: entry 'key'", what) for invalid JSON, unknown keys (with a
/// "did you mean" hint), a missing or non-positive scale, an up axis other than
/// "y"/"z", and joint entries that are not a string, a list of strings or null.
JointMap parseJointMap(const std::string& json, const std::string& where);
/// The joint map shipped with trj for CMU's BVH skeleton (path of the file):
/// configs/joint_maps/cmu.json below the working directory, else in the source tree
/// trj was built from.
std::string defaultJointMapPath();

/// Reads and parses a joint map file. Throws InputError naming `path`.
JointMap loadJointMap(const std::string& path);

/// A joint map resolved against one clip and one target tree.
struct ResolvedJointMap {
  std::vector<int> bvhJoint;  ///< per target joint: its BVH joint index, or -1 if unmapped
};

/// Resolves `map` for `clip` and `target`. Throws InputError naming map.source and
/// the entry for: a target joint name the target tree does not have (with a hint),
/// an entry none of whose BVH names is in the clip, two target joints mapped to one
/// BVH joint, a mapped joint whose BVH joint is not below the BVH joint of its
/// nearest mapped target ancestor, and an unmapped target root; InputError("target
/// skeleton") if `target` is not a valid topologically ordered tree.
ResolvedJointMap resolveJointMap(const Bvh& clip, const JointMap& map, const Skeleton& target);

struct BvhToSmplOptions {
  /// Output frame rate; 0 keeps the clip's (1 / frame time). Resampling
  /// interpolates local rotations (slerp) and the translation (linearly).
  double targetFps = 0.0;
  /// Scale the root path (after map.scale) by the ratio of leg lengths: the length of
  /// the mapped chain from the root to the target's lowest mapped joint at rest (for
  /// SMPL pelvis - hip - knee - ankle - foot), in the target over the clip. The
  /// target's stance foot then stays at one height however much the knees bend, and
  /// its strides fit its legs. Off: map.scale alone.
  bool scaleTranslationToTarget = true;
};

/// Converts `clip` to joint angles of `target`. `targetRestJoints`: J x 3 rest
/// joint positions of the target (metres, Y up; SMPL's T-pose for SMPL). Returns a
/// Motion with target's skeleton, N x 3J local axis-angle poses (unmapped joints
/// zero), N x 3 root translation in metres (Y up; posed root = rest root + trans),
/// fps from the frame time (or options.targetFps) and name = clip.source.
/// Throws InputError for everything resolveJointMap rejects, a clip without frames,
/// a rest-joint table of the wrong shape or with non-finite values, and a bad
/// targetFps; RuntimeFailure if a non-finite value would reach the output.
Motion bvhToSmpl(const Bvh& clip, const JointMap& map, const Skeleton& target,
                 const RowMatrixXd& targetRestJoints, const BvhToSmplOptions& options = {});

}  // namespace trj
