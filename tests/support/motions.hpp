// Motions in the layouts of real capture, made from the built-in procedural ones.
#pragma once

#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/skeleton.hpp"

namespace trj::test {

/// The built-in walk (`frames` frames at `fps`) as an AMASS file stores it: on
/// SMPL-H's 52 joints (the hands at zero), Z up about the reference body's root,
/// 16 zero betas. `walk`, if given, receives the procedural walk it was made from
/// (SMPL tree, Y up).
inline Motion amassWalk(int frames, double fps, Motion* walk = nullptr) {
  ProceduralMotionOptions po;
  po.frames = frames;
  po.fps = fps;
  const Motion w = makeProceduralMotion("walk", po);
  Motion amass = w;
  amass.skeleton = smplhSkeleton();
  amass.poses = mapPoses(w.poses, w.skeleton, smplhSkeleton());
  amass.betas = Eigen::VectorXd::Zero(16);
  amass = yUpToZUp(amass, proceduralReferenceBody().joints.row(0).transpose());
  if (walk) *walk = w;
  return amass;
}

}  // namespace trj::test
