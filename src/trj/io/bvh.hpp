// BVH (Biovision Hierarchy) motion files: reading and writing (the forward
// kinematics of a clip are in body/bvh_kinematics.hpp).
//
// A BVH file is a joint tree (HIERARCHY: ROOT / JOINT / End Site blocks with an
// OFFSET and a CHANNELS list each) followed by MOTION: a frame count, a frame time
// and one line of channel values per frame. Conventions used throughout trj:
//  - A joint's rotation is the product of its rotation channels in file order,
//    R = R_c1 * R_c2 * R_c3 (intrinsic; "Zrotation Xrotation Yrotation" is
//    eulerToMatrix(.., "ZXY")), angles in degrees in the file.
//  - Position channels, where a joint has them, give that coordinate of the joint's
//    translation relative to its parent, replacing the OFFSET's (exporters that write
//    6 channels on every joint store the bone offset there). Axes without a position
//    channel keep the OFFSET value.
//  - The rest pose is every joint at its OFFSET with no rotation.
//  - World transform of joint j: W_j = W_parent * R_j, P_j = P_parent + W_parent * t_j.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "trj/core/matrix.hpp"
#include "trj/core/skeleton.hpp"

namespace trj {

enum class BvhChannel { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

/// "Xposition", ..., "Zrotation" (the spelling written to files).
const char* bvhChannelName(BvhChannel c);

/// One joint of the hierarchy.
struct BvhJoint {
  std::string name;
  int parent = -1;                                     ///< index into Bvh::joints, -1 for ROOT
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();    ///< from the parent, parent's rest frame, file units
  std::vector<BvhChannel> channels;                    ///< in file order
  int firstChannel = 0;                                ///< column of channels[0] in Bvh::frames
  std::vector<Eigen::Vector3d> endSites;               ///< End Site offsets in this joint's frame, file units
};

/// A whole clip. Joints are in file (depth-first) order, joints[0] is the ROOT and
/// every parent comes before its children; channel columns follow the same order.
struct Bvh {
  std::vector<BvhJoint> joints;
  double frameTime = 1.0 / 30.0;  ///< seconds per frame
  RowMatrixXd frames;             ///< numFrames x numChannels; positions in file units, rotations in degrees
  std::string source;             ///< the file it came from (used in error messages)

  int numJoints() const { return int(joints.size()); }
  int numFrames() const { return int(frames.rows()); }
  /// Total channel count (sum over joints).
  int numChannels() const;
  double fps() const { return 1.0 / frameTime; }
  /// Index of the joint called `name` (case-sensitive), or -1.
  int find(const std::string& name) const;
  /// Names and parents as a Skeleton.
  Skeleton skeleton() const;
};

/// Parses BVH text. `where` names the source in errors ("clip.bvh"). Line endings
/// LF, CRLF or CR; keywords are case-insensitive; a joint name is the rest of its
/// line. Throws InputError("where:line", what) for: a text that is not BVH (binary
/// data, missing HIERARCHY), unknown keywords, unbalanced braces or a truncated
/// hierarchy, a missing OFFSET, bad CHANNELS lists, duplicate joint names, a
/// missing MOTION section or Frames/Frame Time header, a non-positive frame time,
/// a frame line with the wrong number of values, non-numeric or non-finite
/// (NaN, inf) values, and a frame count that differs from "Frames:". Memory and
/// time are linear in the text size whatever the header claims.
Bvh parseBvh(const std::string& text, const std::string& where);

/// Reads and parses a BVH file (see parseBvh). Throws InputError naming `path`.
Bvh readBvh(const std::string& path);

/// The clip as BVH text (tab-indented; numbers in shortest round-trip form, so
/// parseBvh(formatBvh(c)) reproduces every value exactly). Throws RuntimeFailure if
/// a frame value, offset or the frame time is not finite; TRJ_ASSERT on a clip
/// whose structure is inconsistent (parents not before children, joints not in
/// depth-first order, wrong firstChannel, frames with the wrong column count).
std::string formatBvh(const Bvh& clip);

/// Writes formatBvh(clip) to `path` atomically. Throws as formatBvh and
/// RuntimeFailure if the file cannot be written.
void writeBvh(const std::string& path, const Bvh& clip);

/// Whether `c` is a rotation channel (else a position channel), and its axis (0-2).
bool isRotationChannel(BvhChannel c);
int channelAxis(BvhChannel c);

}  // namespace trj
