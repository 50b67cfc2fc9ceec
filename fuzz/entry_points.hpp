// The fuzzing entry points: one function per reader of outside input, fed the raw
// bytes of one input. The libFuzzer harnesses (fuzz/fuzz_<reader>.cpp, clang build)
// and the gcc build's regression test (tests/unit/test_fuzz_regressions.cpp, which
// replays tests/data/fuzz/<reader>/*) call the same functions.
//
// What counts as a failure, for every entry point:
//  - a crash, an AddressSanitizer / UndefinedBehaviorSanitizer / LeakSanitizer
//    report, a hang (libFuzzer's -timeout) or an allocation beyond -rss_limit_mb;
//  - any exception other than trj::Error leaving the reader (the readers promise
//    typed errors naming the file: a std::out_of_range or nlohmann::json::exception
//    escaping is a bug), and a TRJ_ASSERT failure ("internal error: ..."), which
//    is a trj::RuntimeFailure but by definition a bug;
//  - a result that breaks the reader's documented contract (ContractBroken below):
//    e.g. readObj returning a face index out of range, a .npy array whose data does
//    not match its shape, a BVH clip that does not survive formatBvh/parseBvh, a
//    resolved config that does not read back.
// A trj::Error thrown for bad input is the expected outcome and is ignored.
//
// Path-based readers get the input as a file in this process's scratch folder
// (scratch(): under $TRJ_FUZZ_TMP, else /dev/shm, removed at exit).
#pragma once

#include <unistd.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <spdlog/spdlog.h>

#include "support/body_models.hpp"
#include "support/meshes.hpp"
#include "trj/body/amass.hpp"
#include "trj/body/body_model.hpp"
#include "trj/body/bvh_kinematics.hpp"
#include "trj/body/bvh_to_smpl.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/config/eval_config.hpp"
#include "trj/config/json_config.hpp"
#include "trj/config/model_config.hpp"
#include "trj/config/retarget_config.hpp"
#include "trj/config/train_config.hpp"
#include "trj/core/error.hpp"
#include "trj/data/make_dataset.hpp"
#include "trj/io/bvh.hpp"
#include "trj/io/dataset.hpp"
#include "trj/io/mesh_import.hpp"
#include "trj/io/npy.hpp"
#include "trj/io/obj.hpp"
#include "trj/io/pc2.hpp"
#include "trj/io/zip_archive.hpp"
#ifdef TRJ_FUZZ_EVAL_CONFIGS
#include "trj/eval/experiment.hpp"
#include "trj/eval/study.hpp"
#endif

namespace trj::fuzz {

// ---- failures and scratch files ------------------------------------------------

/// A reader returned something its contract rules out. Not a trj::Error, so that it
/// escapes the harness (libFuzzer reports the uncaught exception as a crash, with
/// the stack of the throw) and fails the regression test.
class ContractBroken : public std::logic_error {
 public:
  explicit ContractBroken(const std::string& what) : std::logic_error("fuzz: contract broken: " + what) {}
};

inline void expect(bool ok, const std::string& what) {
  if (!ok) throw ContractBroken(what);
}

/// TRJ_ASSERT's errors: RuntimeFailure("internal error: ...").
inline bool isInternalError(const Error& e) { return std::string(e.what()).rfind("internal error", 0) == 0; }

/// `read()`, or nothing when it throws the trj::Error that bad input calls for. An
/// internal error (TRJ_ASSERT) is rethrown as ContractBroken.
template <typename F>
auto attempt(F&& read) -> std::optional<std::decay_t<decltype(read())>> {
  try {
    return read();
  } catch (const Error& e) {
    if (isInternalError(e)) throw ContractBroken(e.what());
    return std::nullopt;
  }
}

/// Whether `run()` returned (false: it threw a trj::Error, as attempt()).
template <typename F>
bool tolerate(F&& run) {
  return bool(attempt([&] { run(); return true; }));
}

/// `run()`, which must not throw at all: any trj::Error becomes ContractBroken(`what`).
template <typename F>
auto mustWork(const std::string& what, F&& run) -> decltype(run()) {
  try {
    return run();
  } catch (const Error& e) {
    throw ContractBroken(what + ": " + e.what());
  }
}

/// This process's scratch folder, removed when the process exits normally.
inline const std::filesystem::path& scratch() {
  struct Folder {
    std::filesystem::path path;
    Folder() {
      const char* env = std::getenv("TRJ_FUZZ_TMP");
      std::filesystem::path base = env && *env ? env : "/dev/shm";
      std::error_code ec;
      if (!std::filesystem::is_directory(base, ec)) base = std::filesystem::temp_directory_path();
      path = base / ("trj-fuzz-" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Folder() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Folder folder;
  return folder.path;
}

/// Writes `bytes` to scratch()/`name` and returns the path.
inline std::string writeScratch(const std::string& name, const std::string& bytes) {
  const std::filesystem::path p = scratch() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
  return p.string();
}

/// Once per process, before the first input: quiet logging, the scratch folder.
inline void initialize() {
  spdlog::set_level(spdlog::level::off);
  // The mesh importer's child process (io/mesh_import.cpp) gives up before libFuzzer's
  // 10-second timeout would call the input a hang.
  ::setenv("TRJ_IMPORT_TIMEOUT", "5", 0);
  scratch();
}

// ---- OBJ -------------------------------------------------------------------------

/// readObj on the input as a file. Contract: at least one vertex and one face, finite
/// coordinates, every face index in range.
inline bool obj(const std::string& input) {
  const auto m = attempt([&] { return readObj(writeScratch("input.obj", input)); });
  if (!m) return false;
  expect(m->numVertices() > 0 && m->numFaces() > 0, "readObj returned a mesh without vertices or faces");
  expect(m->V.allFinite(), "readObj returned a non-finite coordinate");
  expect(m->F.minCoeff() >= 0 && m->F.maxCoeff() < m->numVertices(), "readObj returned a face index out of range");
  return true;
}

// ---- mesh files through assimp ---------------------------------------------------

/// The formats the mesh harness picks from by the input's first byte.
inline const std::vector<std::string>& meshHarnessExtensions() {
  static const std::vector<std::string> e = {".ply", ".stl", ".off", ".glb", ".gltf", ".fbx", ".dae"};
  return e;
}

/// readMeshFromMemory on the input after its first byte, which picks the format
/// (meshHarnessExtensions()[byte % 7]). assimp is Debian's compiled library: not
/// instrumented, so only its crashes, hangs and the sanitizers' interceptors show its
/// faults. Contract: at least one face, finite coordinates, every index in range, a
/// rotation to Y up.
inline bool mesh(const std::string& input) {
  if (input.empty()) return false;
  const auto& exts = meshHarnessExtensions();
  const std::string ext = exts[size_t(static_cast<unsigned char>(input[0])) % exts.size()];
  const auto m = attempt([&] { return readMeshFromMemory(std::string_view(input).substr(1), ext, "input" + ext); });
  if (!m) return false;
  expect(m->mesh.numFaces() > 0 && m->mesh.numVertices() > 0, "readMesh returned a mesh without faces");
  expect(m->mesh.V.allFinite(), "readMesh returned a non-finite coordinate");
  expect(m->mesh.F.minCoeff() >= 0 && m->mesh.F.maxCoeff() < m->mesh.numVertices(), "readMesh returned a face index out of range");
  expect((m->toYUp * m->toYUp.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12, "toYUp is not a rotation");
  expect(m->metresPerUnit > 0 && std::isfinite(m->metresPerUnit), "metresPerUnit is not a positive length");
  return true;
}

// ---- .npy, .npz and the zip layer ------------------------------------------------

/// The invariants of an NpyArray as the readers return it.
inline void checkArray(const NpyArray& a, const std::string& who) {
  expect(a.ndim() <= 64, who + ": more than 64 dimensions");
  for (int64_t s : a.shape) expect(s >= 0, who + ": negative dimension");
  expect(a.itemsize >= 0, who + ": negative itemsize");
  if (a.dtype == DType::unicode) expect(a.itemsize % 4 == 0, who + ": '<U' itemsize not a multiple of 4");
  expect(a.data.size() == size_t(a.numel()) * size_t(a.itemsize), who + ": data size differs from shape x itemsize");
}

inline void expectSameArray(const NpyArray& a, const NpyArray& b, const std::string& who) {
  expect(a.dtype == b.dtype && a.itemsize == b.itemsize, who + ": dtype changed");
  expect(a.shape == b.shape, who + ": shape changed from " + shapeString(a.shape) + " to " + shapeString(b.shape));
  expect(a.data == b.data, who + ": data changed");
}

/// The accessors every reader of a known layout uses, each allowed to refuse.
inline void exerciseArray(const NpyArray& a) {
  const bool numeric = a.dtype != DType::unicode && a.dtype != DType::bytes;
  if (const auto d = attempt([&] { return a.toDoubles("array"); }))
    expect(d->size() == size_t(a.numel()), "toDoubles: wrong element count");
  else
    expect(!numeric, "toDoubles refused a numeric array");
  if (const auto i = attempt([&] { return a.toInt64("array"); }))
    expect(i->size() == size_t(a.numel()), "toInt64: wrong element count");
  tolerate([&] { a.toString("array"); });
  if (a.ndim() == 2 && numeric) {
    const auto m = mustWork("toMatrix of a 2-d numeric array", [&] { return a.toMatrix("array"); });
    expect(m.rows() == a.shape[0] && m.cols() == a.shape[1], "toMatrix: wrong size");
  }
  describe(a);
}

/// parseNpy on the input. Contract: a consistent array, accessors that refuse only
/// what they document, and serializeNpy/parseNpy reproducing it exactly.
inline bool npy(const std::string& input) {
  const auto a = attempt([&] { return parseNpy(input, "input.npy"); });
  if (!a) return false;
  checkArray(*a, "parseNpy");
  exerciseArray(*a);
  const NpyArray back = mustWork("serializeNpy round trip", [&] { return parseNpy(serializeNpy(*a), "serialized"); });
  expectSameArray(*a, back, "serializeNpy round trip");
  return true;
}

/// parseNpz on the input. Contract: consistent arrays, and writeNpz/readNpz
/// reproducing the archive (writeNpz may refuse an entry name it cannot write).
inline bool npz(const std::string& input) {
  const auto a = attempt([&] { return parseNpz(input, "input.npz"); });
  if (!a) return false;
  for (const auto& [name, array] : *a) {
    checkArray(array, "parseNpz entry '" + name + "'");
    exerciseArray(array);
  }
  const std::string path = (scratch() / "roundtrip.npz").string();
  if (!tolerate([&] { writeNpz(path, *a); })) return false;
  const NpzArchive back = mustWork("writeNpz/readNpz round trip", [&] { return readNpz(path); });
  expect(back.size() == a->size(), "writeNpz/readNpz round trip: entry count changed");
  for (const auto& [name, array] : *a) {
    expect(back.count(name) == 1, "writeNpz/readNpz round trip: entry '" + name + "' lost");
    expectSameArray(array, back.at(name), "writeNpz/readNpz round trip of '" + name + "'");
  }
  return true;
}

/// ZipReader on the input: every member checked, and read when the archive is
/// consistent. Contract: read() returns as many bytes as the member claims.
inline bool zip(const std::string& input) {
  const auto z = attempt([&] { return std::make_shared<ZipReader>(input, "input.zip"); });
  if (!z) return false;
  const bool consistent = tolerate([&] { (*z)->checkConsistent(); });
  for (const ZipMember& m : (*z)->members()) {
    const std::string where = "input.zip: entry '" + m.name + "'";
    if (!tolerate([&] { (*z)->checkMember(m, where); }) || !consistent) continue;
    if (const auto bytes = attempt([&] { return (*z)->read(m, where); }))
      expect(bytes->size() == m.size, where + ": read() returned " + std::to_string(bytes->size()) +
                                           " bytes, the member claims " + std::to_string(m.size));
  }
  return true;
}

// ---- body models and motions -----------------------------------------------------

/// loadBodyModel on the input as a file. Contract: the model passes
/// validateBodyModel, and BodyPoser poses its rest pose.
inline bool bodyModel(const std::string& input) {
  const auto m = attempt([&] { return loadBodyModel(writeScratch("model.npz", input)); });
  if (!m) return false;
  mustWork("validateBodyModel of a loaded model", [&] { validateBodyModel(*m, "loaded model"); });
  expect(int(m->skeleton.names.size()) == m->numJoints(), "loadBodyModel: joint names and parents differ in count");
  mustWork("posing a loaded model", [&] {
    BodyPoser poser(*m, Eigen::VectorXd::Zero(m->numShapes()));
    const BodyOutput out = poser.pose(RowMatrixXd::Zero(m->numJoints(), 3), Eigen::Vector3d::Zero());
    expect(out.verts.rows() == m->numVertices() && out.joints.rows() == m->numJoints(), "BodyPoser: wrong output size");
  });
  return true;
}

/// The model the DMPL harness loads components into: 6 vertices, 3 joints.
inline const BodyModel& dmplBaseModel() {
  static const BodyModel model = test::randomModel(6, {-1, 0, 1}, 2, 0, 1);
  return model;
}

/// loadDmpl of the input (as a file) into dmplBaseModel(). Contract: (3V) x D
/// components, finite, that BodyPoser accepts.
inline bool dmpl(const std::string& input) {
  BodyModel m = dmplBaseModel();
  if (!tolerate([&] { loadDmpl(m, writeScratch("dmpl.npz", input)); })) return false;
  expect(m.dmpl_eigvec.rows() == 3 * m.numVertices(), "loadDmpl: components of the wrong row count");
  expect(m.dmpl_eigvec.allFinite(), "loadDmpl: non-finite component");
  mustWork("posing with loaded DMPL components", [&] {
    BodyPoser poser(m, Eigen::VectorXd::Zero(m.numShapes()));
    poser.pose(RowMatrixXd::Zero(m.numJoints(), 3), Eigen::Vector3d::Zero(),
               Eigen::VectorXd::Ones(m.dmpl_eigvec.cols()));
  });
  return true;
}

/// loadAmass on the input as a file. Contract: an SMPL-H motion whose entries agree
/// in frame count, finite, with a positive frame rate; zUpToYUp accepts it.
inline bool amass(const std::string& input) {
  const auto mo = attempt([&] { return loadAmass(writeScratch("motion.npz", input)); });
  if (!mo) return false;
  const int N = mo->numFrames();
  expect(mo->numJoints() == 52 && mo->poses.cols() == 156, "loadAmass: not SMPL-H's 52 joints");
  expect(mo->trans.rows() == N && mo->trans.cols() == 3, "loadAmass: trans is not N x 3");
  expect(mo->dmpls.size() == 0 || mo->dmpls.rows() == N, "loadAmass: dmpls frame count differs");
  expect(mo->poses.allFinite() && mo->trans.allFinite() && mo->betas.allFinite() && mo->dmpls.allFinite(),
         "loadAmass: non-finite value");
  expect(mo->betas.size() >= 1, "loadAmass: no betas");
  expect(std::isfinite(mo->fps) && mo->fps > 0, "loadAmass: frame rate not positive");
  mustWork("zUpToYUp of a loaded motion", [&] { zUpToYUp(*mo); });
  return true;
}

// ---- BVH and joint maps ----------------------------------------------------------

/// The structure parseBvh promises (bvh.hpp): depth-first joints, consistent
/// channel columns, finite values, a positive frame time.
inline void checkClip(const Bvh& c, const std::string& who) {
  expect(c.numJoints() > 0 && c.joints[0].parent == -1, who + ": no root");
  std::set<std::string> names;
  int channel = 0;
  for (int j = 0; j < c.numJoints(); ++j) {
    const BvhJoint& b = c.joints[size_t(j)];
    expect(j == 0 || (b.parent >= 0 && b.parent < j), who + ": a parent after its child");
    expect(names.insert(b.name).second, who + ": joint name '" + b.name + "' twice");
    expect(b.firstChannel == channel, who + ": firstChannel out of order");
    channel += int(b.channels.size());
    expect(b.offset.allFinite(), who + ": non-finite offset");
    for (const auto& e : b.endSites) expect(e.allFinite(), who + ": non-finite End Site");
  }
  expect(c.frames.cols() == channel, who + ": frame columns differ from the channel count");
  expect(c.frames.allFinite(), who + ": non-finite frame value");
  expect(std::isfinite(c.frameTime) && c.frameTime > 0, who + ": frame time not positive");
}

/// parseBvh on the input. Contract: checkClip, formatBvh/parseBvh reproducing the
/// clip exactly, and forward kinematics of its rest pose and first frame.
inline bool bvh(const std::string& input) {
  const auto c = attempt([&] { return parseBvh(input, "input.bvh"); });
  if (!c) return false;
  checkClip(*c, "parseBvh");
  const Bvh back = mustWork("formatBvh/parseBvh round trip", [&] { return parseBvh(formatBvh(*c), "formatted"); });
  expect(back.numJoints() == c->numJoints(), "formatBvh/parseBvh round trip: joint count changed");
  for (int j = 0; j < c->numJoints(); ++j) {
    const BvhJoint &a = c->joints[size_t(j)], &b = back.joints[size_t(j)];
    expect(a.name == b.name && a.parent == b.parent && a.channels == b.channels && a.offset == b.offset &&
               a.endSites == b.endSites,
           "formatBvh/parseBvh round trip: joint '" + a.name + "' changed");
  }
  expect(back.frames.rows() == c->frames.rows() && back.frames == c->frames && back.frameTime == c->frameTime,
         "formatBvh/parseBvh round trip: frames changed");
  mustWork("bvhRestPose of a parsed clip", [&] { bvhRestPose(*c); });
  if (c->numFrames() > 0) mustWork("bvhForwardKinematics of a parsed clip", [&] { bvhForwardKinematics(*c, 0); });
  return true;
}

/// SMPL's T-pose (metres, Y up): the procedural reference body's rest joints.
inline const RowMatrixXd& smplTPose() { return proceduralReferenceBody().joints; }

/// The clip the joint-map harness resolves maps against: SMPL's 24-joint tree with
/// CMU's MotionBuilder joint names (configs/joint_maps/cmu.json; spine2 as an extra
/// joint "Spine1b" that map leaves out), 3 frames at 120 fps.
inline const Bvh& jointMapClip() {
  static const Bvh clip = [] {
    static const char* kNames[24] = {"Hips",          "LeftUpLeg",    "RightUpLeg",     "Spine",
                                     "LeftLeg",       "RightLeg",     "Spine1b",        "LeftFoot",
                                     "RightFoot",     "Spine1",       "LeftToeBase",    "RightToeBase",
                                     "Neck1",         "LeftCollar",   "RightCollar",    "Head",
                                     "LeftArm",       "RightArm",     "LeftForeArm",    "RightForeArm",
                                     "LeftHand",      "RightHand",    "LeftHandIndex1", "RightHandIndex1"};
    const Skeleton& sk = smplSkeleton();
    const RowMatrixXd& J = smplTPose();
    std::vector<std::vector<int>> kids(24);
    for (int j = 1; j < 24; ++j) kids[size_t(sk.parents[size_t(j)])].push_back(j);
    Bvh c;
    c.source = "fuzz-clip.bvh";
    c.frameTime = 1.0 / 120;
    std::vector<int> node(24, -1);  // SMPL joint -> clip joint
    std::vector<int> todo{0};       // depth-first, children in SMPL order
    int channel = 0;
    while (!todo.empty()) {
      const int j = todo.back();
      todo.pop_back();
      BvhJoint b;
      b.name = kNames[j];
      b.parent = j == 0 ? -1 : node[size_t(sk.parents[size_t(j)])];
      b.offset = j == 0 ? Eigen::Vector3d(J.row(0).transpose()) : Eigen::Vector3d((J.row(j) - J.row(sk.parents[size_t(j)])).transpose());
      if (j == 0) b.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
      for (BvhChannel r : {BvhChannel::Zrotation, BvhChannel::Xrotation, BvhChannel::Yrotation}) b.channels.push_back(r);
      if (kids[size_t(j)].empty()) b.endSites.push_back(0.5 * b.offset);
      b.firstChannel = channel;
      channel += int(b.channels.size());
      node[size_t(j)] = c.numJoints();
      c.joints.push_back(b);
      for (auto it = kids[size_t(j)].rbegin(); it != kids[size_t(j)].rend(); ++it) todo.push_back(*it);
    }
    c.frames = RowMatrixXd::Zero(3, channel);
    for (int f = 0; f < 3; ++f)
      for (int k = 0; k < channel; ++k) c.frames(f, k) = k < 3 ? J(0, k) + 0.01 * f : 10.0 * std::sin(0.7 * k + f);
    return c;
  }();
  return clip;
}

/// parseJointMap on the input, then resolveJointMap and bvhToSmpl of jointMapClip()
/// onto SMPL. Contract: a positive finite scale, up 'y' or 'z', and a converted
/// motion of the clip's frames on SMPL's 24 joints with finite values.
inline bool jointMap(const std::string& input) {
  const auto map = attempt([&] { return parseJointMap(input, "input.json"); });
  if (!map) return false;
  expect(std::isfinite(map->scale) && map->scale > 0, "parseJointMap: scale not positive");
  expect(map->up == 'y' || map->up == 'z', "parseJointMap: up axis not y or z");
  const Bvh& clip = jointMapClip();
  if (!attempt([&] { return resolveJointMap(clip, *map, smplSkeleton()); })) return false;
  const auto m = attempt([&] { return bvhToSmpl(clip, *map, smplSkeleton(), smplTPose()); });
  if (!m) return false;
  expect(m->numFrames() == clip.numFrames() && m->poses.cols() == 72 && m->trans.rows() == clip.numFrames(),
         "bvhToSmpl: wrong motion size");
  expect(m->poses.allFinite() && m->trans.allFinite(), "bvhToSmpl: non-finite value");
  return true;
}

// ---- PC2 ---------------------------------------------------------------------------

/// parsePc2 on the input. Contract: frames of one size with finite values, and
/// serializePc2/parsePc2 reproducing the cache exactly (values are float32 already).
inline bool pc2(const std::string& input) {
  const auto c = attempt([&] { return parsePc2(input, "input.pc2"); });
  if (!c) return false;
  expect(std::isfinite(c->startFrame) && std::isfinite(c->sampleRate), "parsePc2: non-finite header value");
  for (const Vertices& f : c->frames) {
    expect(f.rows() == c->numPoints(), "parsePc2: frames differ in size");
    expect(f.allFinite(), "parsePc2: non-finite coordinate");
  }
  const PointCache back = mustWork("serializePc2/parsePc2 round trip", [&] { return parsePc2(serializePc2(*c), "serialized"); });
  expect(back.startFrame == c->startFrame && back.sampleRate == c->sampleRate && back.numSamples() == c->numSamples(),
         "serializePc2/parsePc2 round trip: header changed");
  for (int k = 0; k < c->numSamples(); ++k)
    expect(back.frames[size_t(k)] == c->frames[size_t(k)], "serializePc2/parsePc2 round trip: frame changed");
  return true;
}

// ---- JSON configs ------------------------------------------------------------------

/// `text` as config T, with `overrides` applied as the CLI's --set does. Contract
/// (`roundTrip`): the resolved config (configToJson, saved beside every run and
/// output) reads back to itself. Study configs are never saved resolved, and do not
/// read back (a level without "x" is written as NaN, which the reader refuses).
template <typename T, bool roundTrip = true>
bool configOf(const std::string& text, const std::vector<std::string>& overrides) {
  auto j = attempt([&] { return parseJsonText(text, "input.json"); });
  if (!j) return false;
  for (const auto& o : overrides)
    if (!tolerate([&] { applyOverride(*j, o); })) return false;
  const auto c = attempt([&] { return parseConfig<T>(*j, "input.json"); });
  if (!c) return false;
  if (!roundTrip) return true;
  const nlohmann::json written = configToJson(*c);
  const T again = mustWork("a resolved config read back", [&] { return parseConfig<T>(written, "resolved"); });
  expect(configToJson(again).dump() == written.dump(), "a resolved config read back differs");
  return true;
}

/// A config parser of configKinds(): the JSON text and the overrides; whether it parsed.
using ConfigParser = bool (*)(const std::string& text, const std::vector<std::string>& overrides);

/// The config kinds of the config harness: the first line of its input.
inline const std::vector<std::pair<std::string, ConfigParser>>& configKinds() {
  static const std::vector<std::pair<std::string, ConfigParser>> kinds = {
      {"train", configOf<TrainConfig>},
      {"model", configOf<ModelConfig>},
      {"eval", configOf<EvalConfig>},
      {"retarget", configOf<RetargetConfig>},
      {"dataset", configOf<MakeDatasetConfig>},
#ifdef TRJ_FUZZ_EVAL_CONFIGS
      {"experiment", configOf<ExperimentConfig>},
      {"study", configOf<StudyConfig, false>},
#endif
  };
  return kinds;
}

/// Whether this build parses configs of `kind` (experiment and study configs need
/// trj_ml's eval/experiment.cpp and eval/study.cpp, which only the harness links).
inline bool hasConfigKind(const std::string& kind) {
  for (const auto& k : configKinds())
    if (k.first == kind) return true;
  return false;
}

/// The config harness. Input: a first line naming the kind (configKinds()), then
/// lines "set <key>=<value>" (the CLI's --set), then the JSON text. Unknown kinds
/// are ignored.
inline bool config(const std::string& input) {
  size_t pos = input.find('\n');
  if (pos == std::string::npos) return false;
  const std::string kind = input.substr(0, pos);
  std::vector<std::string> overrides;
  ++pos;
  while (input.compare(pos, 4, "set ") == 0) {
    const size_t end = input.find('\n', pos);
    if (end == std::string::npos) return false;
    overrides.push_back(input.substr(pos + 4, end - pos - 4));
    pos = end + 1;
  }
  for (const auto& k : configKinds())
    if (k.first == kind) return k.second(input.substr(pos), overrides);
  return false;
}

// ---- dataset manifests -------------------------------------------------------------

/// The sequence files a fuzzed manifest can refer to, written by DatasetWriter into
/// `folder` (with its manifest.json): sequences/tiny0.npz (a 3 x 3 grid, 2 frames,
/// stored) and sequences/tiny1.npz (an icosahedron, 1 frame, deflated), on a
/// 3-joint chain.
inline std::string writeTinyDataset(const std::string& folder) {
  Skeleton sk;
  sk.names = {"root", "mid", "tip"};
  sk.parents = {-1, 0, 1};
  DatasetWriter w(folder, sk, {{"source", "fuzz"}}, /*overwrite=*/true);
  const Mesh meshes[2] = {test::grid(2), test::icosphere(0)};
  for (int k = 0; k < 2; ++k) {
    Sequence s;
    s.name = "tiny" + std::to_string(k);
    s.category = k == 0 ? "walk" : "hop";
    s.subject = "s" + std::to_string(k);
    s.split = k == 0 ? "train" : "test";
    s.rest = meshes[k];
    const int T = 2 - k, V = s.rest.numVertices();
    s.vertices.resize(size_t(T) * size_t(V) * 3);
    for (size_t i = 0; i < s.vertices.size(); ++i) s.vertices[i] = float(0.01 * double(i % 97));
    s.poses = RowMatrixXd::Constant(T, 9, 0.1);
    s.poses.leftCols(3).setZero();
    s.rootOrient = RowMatrixXd::Zero(T, 3);
    s.trans = RowMatrixXd::Constant(T, 3, 0.5);
    s.betas = Eigen::VectorXd::Ones(4);
    s.parents = sk.parents;
    s.fps = 30;
    w.add(s, /*compress=*/k == 1);
  }
  return w.finish();
}

/// openDataset on a folder whose manifest.json is the input (beside the sequences of
/// writeTinyDataset), then loadSequence of the first 4 sequences, describeDataset and
/// select. Contract: a loaded sequence has the sizes its manifest record gives.
inline bool dataset(const std::string& input) {
  static const std::string folder = [] {
    const std::string f = (scratch() / "dataset").string();
    writeTinyDataset(f);
    return f;
  }();
  writeScratch("dataset/manifest.json", input);
  const auto d = attempt([&] { return openDataset(folder); });
  if (!d) return false;
  expect(!d->sequences.empty(), "openDataset: no sequences");
  expect(d->skeleton.names.size() == d->skeleton.parents.size(), "openDataset: skeleton names and parents differ");
  const int J = d->skeleton.numJoints();
  for (int i = 0; i < std::min<int>(4, int(d->sequences.size())); ++i) {
    const SequenceInfo& info = d->sequences[size_t(i)];
    const auto s = attempt([&] { return loadSequence(*d, i); });
    if (!s) continue;
    const size_t T = size_t(info.frames), V = size_t(info.vertices);
    expect(s->frames() == info.frames && s->rest.numVertices() == info.vertices && s->rest.numFaces() == info.faces,
           "loadSequence: sizes differ from the manifest");
    expect(s->vertices.size() == T * V * 3 && s->poses.cols() == 3 * J && s->rootOrient.rows() == info.frames &&
               s->trans.rows() == info.frames,
           "loadSequence: entry sizes differ from the manifest");
    expect(s->rest.F.size() == 0 || (s->rest.F.minCoeff() >= 0 && s->rest.F.maxCoeff() < info.vertices),
           "loadSequence: face index out of range");
  }
  mustWork("describeDataset of an opened dataset", [&] { describeDataset(*d).dump(); });
  d->select("train");
  d->categories();
  return true;
}

// ---- the table ---------------------------------------------------------------------

/// One entry point per reader, by the name of its harness (fuzz_<name>) and of its
/// corpus and regression folders (build-fuzz/corpus/<name>, tests/data/fuzz/<name>).
struct EntryPoint {
  const char* name;
  bool (*run)(const std::string& input);  ///< whether the reader accepted the input
};

inline const std::vector<EntryPoint>& entryPoints() {
  static const std::vector<EntryPoint> all = {
      {"obj", obj},       {"npy", npy},         {"npz", npz},       {"zip", zip},
      {"body_model", bodyModel}, {"dmpl", dmpl}, {"amass", amass},  {"bvh", bvh},
      {"joint_map", jointMap},   {"pc2", pc2},   {"config", config}, {"dataset", dataset},
      {"mesh", mesh},
  };
  return all;
}

}  // namespace trj::fuzz
