#include "trj/retarget/motion_source.hpp"

#include <filesystem>

#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/bvh_to_smpl.hpp"
#include "trj/body/pose_coverage.hpp"
#include "trj/core/error.hpp"
#include "trj/core/memory.hpp"
#include "trj/io/bvh.hpp"

namespace fs = std::filesystem;

namespace trj {

namespace {
void cut(Motion& m, int frames) {
  if (frames <= 0 || m.numFrames() <= frames) return;
  m.poses.conservativeResize(frames, Eigen::NoChange);
  m.trans.conservativeResize(frames, Eigen::NoChange);
  if (m.dmpls.rows() > 0) m.dmpls.conservativeResize(frames, Eigen::NoChange);
}
}  // namespace

Motion loadSourceMotion(const std::string& spec, const MotionSourceOptions& o) {
  std::string name = spec.rfind("builtin:", 0) == 0 ? spec.substr(8) : spec;
  std::string ext = fs::path(spec).extension().string();
  for (auto& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  Motion m;
  if (isBuiltinMotion(name) || spec.rfind("builtin:", 0) == 0) {
    // InputError lists the valid names. About 8 kB a frame: the generator's arrays,
    // the poses, their features and the tensor the networks read.
    const int frames = o.frames > 0 ? o.frames : 150;
    requireMemory(8e3 * frames, spec, "for " + std::to_string(frames) + " frames of motion");
    m = makeBuiltinMotion(name, frames, o.fps, o.seed);
  } else if (ext == ".npz") {
    m = loadAmass(spec);
    Eigen::Vector3d root = o.restJoints.rows() > 0 ? Eigen::Vector3d(o.restJoints.row(0).transpose()) : Eigen::Vector3d::Zero();
    m = resample(zUpToYUp(m, root), o.fps);
    cut(m, o.frames);
  } else if (ext == ".bvh") {
    Bvh clip = readBvh(spec);
    JointMap map = loadJointMap(o.jointMap.empty() ? defaultJointMapPath() : o.jointMap);
    if (o.restJoints.rows() != o.skeleton.numJoints())
      throw InputError(spec, "the checkpoint stores no rest joints for its skeleton; BVH clips cannot be converted");
    BvhToSmplOptions bo;
    bo.targetFps = o.fps;
    m = bvhToSmpl(clip, map, o.skeleton, o.restJoints, bo);
    cut(m, o.frames);
  } else {
    std::string list;
    for (const auto& n : builtinMotionNames()) list += (list.empty() ? "" : ", ") + n;
    throw InputError(spec, "not a motion: expected an AMASS .npz, a .bvh or a built-in motion (" + list + ")");
  }
  if (m.numFrames() < 1) throw InputError(spec, "motion has no frames");
  if (m.numJoints() != o.skeleton.numJoints() || m.skeleton.parents != o.skeleton.parents)
    m.poses = mapPoses(m.poses, m.skeleton, o.skeleton, spec);
  m.skeleton = o.skeleton;
  if (!m.poses.allFinite() || !m.trans.allFinite()) throw InputError(spec, "motion has non-finite values");
  return m;
}

}  // namespace trj
