// BVH files (parse, write, malformed input), forward kinematics of BVH clips and of
// rest-joint trees, and the conversion of BVH clips to SMPL joint angles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <unistd.h>

#include "trj/body/bvh_to_smpl.hpp"
#include "trj/body/forward_kinematics.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/rotation.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/core/atomic_file.hpp"
#include "trj/core/error.hpp"
#include "trj/body/bvh_kinematics.hpp"
#include "trj/io/bvh.hpp"

using namespace trj;
namespace fs = std::filesystem;

namespace {

/// A folder of this process's own, removed when the tests end.
struct TempDir {
  fs::path path = fs::temp_directory_path() / ("trj_test_bvh_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

const fs::path& tempDir() {
  static const TempDir dir;
  return dir.path;
}

/// An SMPL-like T-pose (metres, Y up, floor at y = 0, facing +Z): the procedural
/// motions' reference body, stood on the floor.
RowMatrixXd smplTPose() {
  const ProceduralReferenceBody& body = proceduralReferenceBody();
  RowMatrixXd J = body.joints;
  J.col(1).array() -= body.ground_y;
  return J;
}

Eigen::Matrix3d rotZ(double deg) { return Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d rotY(double deg) { return Eigen::AngleAxisd(deg * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

Eigen::Matrix3d randomRotation(std::mt19937& rng, double maxAngle) {
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(0, maxAngle);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng));
  return Eigen::AngleAxisd(u(rng), axis.normalized()).toRotationMatrix();
}

// ---------------------------------------------------------------------------------
// A small valid file; the malformed-input tests edit single lines of it.
const char* kSmall =
    "HIERARCHY\n"                                                                   // 1
    "ROOT Hips\n"                                                                   // 2
    "{\n"                                                                           // 3
    "\tOFFSET 0 0 0\n"                                                              // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"    // 5
    "\tJOINT Chest\n"                                                               // 6
    "\t{\n"                                                                         // 7
    "\t\tOFFSET 0 5 0\n"                                                            // 8
    "\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n"                                // 9
    "\t\tEnd Site\n"                                                                // 10
    "\t\t{\n"                                                                       // 11
    "\t\t\tOFFSET 0 3 0\n"                                                          // 12
    "\t\t}\n"                                                                       // 13
    "\t}\n"                                                                         // 14
    "}\n"                                                                           // 15
    "MOTION\n"                                                                      // 16
    "Frames: 2\n"                                                                   // 17
    "Frame Time: 0.0333333\n"                                                       // 18
    "0 1 2 3 4 5 6 7 8\n"                                                           // 19
    "1 2 3 4 5 6 7 8 9\n";                                                          // 20

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (c == '\n') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

/// kSmall with line `n` (1-based) replaced by `replacement` (no line at all if null).
std::string withLine(int n, const char* replacement) {
  std::string out;
  std::vector<std::string> ls = lines(kSmall);
  for (size_t i = 0; i < ls.size(); ++i) {
    if (int(i) + 1 == n) {
      if (replacement) out += std::string(replacement) + "\n";
    } else {
      out += ls[i] + "\n";
    }
  }
  return out;
}

std::string parseError(const std::string& text) {
  try {
    parseBvh(text, "bad.bvh");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

void expectErrorAt(const std::string& text, int line, const std::string& what) {
  std::string msg = parseError(text);
  EXPECT_NE(msg.find("bad.bvh:" + std::to_string(line) + ": "), std::string::npos) << msg;
  EXPECT_NE(msg.find(what), std::string::npos) << msg;
}

// ---------------------------------------------------------------------------------
// Synthetic clips from the SMPL-like tree.

struct SynthOptions {
  bool tpose = false;         ///< rest pose = the target's T-pose exactly (else arms down, legs apart, ...)
  bool cmuLike = false;       ///< drop spine2, insert zero-offset joints like CMU's LHipJoint, lowerneck, lhand
  bool rotateLowerNeck = false;
  double unitsPerMetre = 1.0;
  int frames = 30;
  double frameTime = 1.0 / 120;
  unsigned seed = 7;
};

struct Synth {
  Bvh clip;
  std::vector<std::string> bvhName;  ///< per SMPL joint ("" when the clip has none)
};

Synth makeClip(const SynthOptions& o) {
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> lengthFactor(0.8, 1.25);
  // Rest offsets of the SMPL tree, then a different rest pose.
  std::vector<Eigen::Vector3d> off(24, Eigen::Vector3d::Zero());
  for (int j = 1; j < 24; ++j) off[size_t(j)] = (J.row(j) - J.row(sk.parents[size_t(j)])).transpose();
  if (!o.tpose) {
    for (int j : {18, 20, 22}) off[size_t(j)] = rotZ(-70) * off[size_t(j)];  // left arm down
    for (int j : {19, 21, 23}) off[size_t(j)] = rotZ(70) * off[size_t(j)];   // right arm down
    for (int j : {20, 22}) off[size_t(j)] = rotY(-30) * off[size_t(j)];      // elbows bent forward
    for (int j : {21, 23}) off[size_t(j)] = rotY(30) * off[size_t(j)];
    for (int j : {4, 7, 10}) off[size_t(j)] = rotZ(8) * off[size_t(j)];      // legs apart
    for (int j : {5, 8, 11}) off[size_t(j)] = rotZ(-8) * off[size_t(j)];
    for (int j = 1; j < 24; ++j) off[size_t(j)] = rotY(25) * (lengthFactor(rng) * off[size_t(j)]);
  }
  for (auto& v : off) v *= o.unitsPerMetre;

  // Depth-first order over the SMPL tree, with CMU-like edits.
  struct Node {
    std::string name;
    int parent;
    Eigen::Vector3d offset;
    int smpl;       // SMPL joint or -1
    bool frozen;    // rotation kept at zero
  };
  std::vector<Node> nodes;
  std::vector<std::vector<int>> kids(24);
  for (int j = 1; j < 24; ++j) kids[size_t(sk.parents[size_t(j)])].push_back(j);
  std::vector<std::pair<int, int>> todo{{0, -1}};  // (smpl joint, parent node)
  while (!todo.empty()) {
    auto [j, parentNode] = todo.back();
    todo.pop_back();
    Eigen::Vector3d offset = off[size_t(j)];
    if (o.cmuLike && j == 6) {  // spine2: skipped, its children hang from spine1
      for (auto it = kids[6].rbegin(); it != kids[6].rend(); ++it) {
        off[size_t(*it)] += offset;
        todo.push_back({*it, parentNode});
      }
      continue;
    }
    if (o.cmuLike && (j == 1 || j == 12 || j == 22 || j == 23)) {
      const char* extra = j == 1 ? "L_hipjoint" : j == 12 ? "lowerneck" : j == 22 ? "lhand" : "rhand";
      bool frozen = j == 1 || (j == 12 && !o.rotateLowerNeck);
      nodes.push_back({extra, parentNode, Eigen::Vector3d::Zero(), -1, frozen});
      parentNode = int(nodes.size()) - 1;
    }
    nodes.push_back({"b_" + sk.names[size_t(j)], parentNode, offset, j, false});
    int me = int(nodes.size()) - 1;
    for (auto it = kids[size_t(j)].rbegin(); it != kids[size_t(j)].rend(); ++it) todo.push_back({*it, me});
  }

  Synth s;
  s.bvhName.assign(24, "");
  Bvh& clip = s.clip;
  const char* orders[] = {"ZXY", "ZYX", "XYZ", "YXZ", "XZY", "YZX"};
  int channel = 0;
  for (size_t n = 0; n < nodes.size(); ++n) {
    BvhJoint b;
    b.name = nodes[n].name;
    b.parent = nodes[n].parent;
    b.offset = nodes[n].offset;
    bool positions = n == 0 || nodes[n].smpl == 4;  // the root and one joint with 6 channels
    if (positions)
      b.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    for (char c : std::string(orders[n % 6])) b.channels.push_back(BvhChannel(int(BvhChannel::Xrotation) + (c - 'X')));
    b.firstChannel = channel;
    channel += int(b.channels.size());
    if (nodes[n].smpl >= 0 && kids[size_t(nodes[n].smpl)].empty()) b.endSites.push_back(0.5 * b.offset + Eigen::Vector3d(0, 0, 0.01));
    if (nodes[n].smpl >= 0) s.bvhName[size_t(nodes[n].smpl)] = b.name;
    clip.joints.push_back(b);
  }
  clip.frameTime = o.frameTime;
  clip.source = "synthetic.bvh";
  clip.frames = RowMatrixXd::Zero(o.frames, channel);
  Eigen::Vector3d root = J.row(0).transpose() * o.unitsPerMetre;
  std::normal_distribution<double> step(0, 0.02 * o.unitsPerMetre);
  for (int f = 0; f < o.frames; ++f) {
    root += Eigen::Vector3d(step(rng), step(rng), step(rng) + 0.01 * o.unitsPerMetre);
    for (int j = 0; j < clip.numJoints(); ++j) {
      Eigen::Matrix3d R = nodes[size_t(j)].frozen ? Eigen::Matrix3d::Identity() : randomRotation(rng, 1.3);
      setBvhJointRotation(clip, f, j, R);
    }
    setBvhJointTranslation(clip, f, 0, root);
    for (int j = 1; j < clip.numJoints(); ++j)
      if (clip.joints[size_t(j)].channels.size() == 6) setBvhJointTranslation(clip, f, j, clip.joints[size_t(j)].offset);
  }
  return s;
}

/// A joint map file mapping every SMPL joint to its synthetic BVH joint.
std::string writeMap(const Synth& s, double scale, const char* up, const std::string& name) {
  std::string json = "{\n  \"scale\": " + std::to_string(scale) + ",\n  \"up\": \"" + up + "\",\n  \"joints\": {\n";
  const Skeleton& sk = smplSkeleton();
  for (int j = 0; j < 24; ++j) {
    std::string value = s.bvhName[size_t(j)].empty() ? "null" : "\"" + s.bvhName[size_t(j)] + "\"";
    if (j == 0) value = "[\"NotInTheClip\", " + value + "]";  // alternatives: the first present wins
    json += "    \"" + sk.names[size_t(j)] + "\": " + value + (j < 23 ? ",\n" : "\n");
  }
  json += "  }\n}\n";
  std::string path = (tempDir() / name).string();
  writeFileAtomic(path, json);
  return path;
}

/// Largest angle-free direction error |d_smpl - d_bvh| over every mapped bone (a
/// mapped joint to its nearest mapped descendants) and frame; `checked` counts bones.
double boneDirectionError(const Bvh& clip, const Motion& m, const RowMatrixXd& rest, const ResolvedJointMap& r,
                          const Eigen::Matrix3d& U, int* checked, const std::set<int>& skipChildren = {}) {
  const Skeleton& sk = m.skeleton;
  double worst = 0;
  std::set<std::pair<int, int>> bones;
  for (int f = 0; f < m.numFrames(); ++f) {
    JointTransforms smpl = forwardKinematics(m, rest, f);
    BvhPose bvh = bvhForwardKinematics(clip, f);
    for (int k = 1; k < sk.numJoints(); ++k) {
      if (r.bvhJoint[size_t(k)] < 0 || skipChildren.count(k)) continue;
      int t = sk.parents[size_t(k)];
      while (t >= 0 && r.bvhJoint[size_t(t)] < 0) t = sk.parents[size_t(t)];
      if (t < 0) continue;
      Eigen::Vector3d db = U * (bvh.positions.row(r.bvhJoint[size_t(k)]) - bvh.positions.row(r.bvhJoint[size_t(t)])).transpose();
      if (db.norm() < 1e-9) continue;  // zero-length BVH bone: no direction
      Eigen::Vector3d ds = (smpl.positions.row(k) - smpl.positions.row(t)).transpose();
      worst = std::max(worst, (ds.normalized() - db.normalized()).norm());
      bones.insert({t, k});
    }
  }
  if (checked) *checked = int(bones.size());
  return worst;
}

/// The clip in Z-up coordinates: every offset, rotation and position turned by U^T,
/// where U turns Z up into Y up.
Bvh toZUp(const Bvh& clip) {
  const Eigen::Matrix3d U = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Bvh z = clip;
  for (BvhJoint& b : z.joints) {
    b.offset = U.transpose() * b.offset;
    for (auto& e : b.endSites) e = U.transpose() * e;
  }
  for (int f = 0; f < clip.numFrames(); ++f) {
    for (int j = 0; j < clip.numJoints(); ++j) {
      setBvhJointRotation(z, f, j, U.transpose() * bvhJointRotation(clip, j, clip.frames.row(f)) * U);
      if (clip.joints[size_t(j)].channels.size() == 6) {
        BvhPose p = bvhForwardKinematics(clip, f);
        Eigen::Vector3d t = j == 0 ? Eigen::Vector3d(p.positions.row(0).transpose()) : clip.joints[size_t(j)].offset;
        setBvhJointTranslation(z, f, j, U.transpose() * t);
      }
    }
  }
  return z;
}

}  // namespace

// ================================ parsing ========================================

TEST(BvhParse, SmallFile) {
  Bvh b = parseBvh(kSmall, "small.bvh");
  ASSERT_EQ(b.numJoints(), 2);
  EXPECT_EQ(b.joints[0].name, "Hips");
  EXPECT_EQ(b.joints[1].name, "Chest");
  EXPECT_EQ(b.joints[1].parent, 0);
  EXPECT_EQ(b.joints[1].offset, Eigen::Vector3d(0, 5, 0));
  EXPECT_EQ(b.joints[0].channels.size(), 6u);
  EXPECT_EQ(bvhRotationOrder(b.joints[0]), "ZXY");
  EXPECT_EQ(b.joints[1].firstChannel, 6);
  ASSERT_EQ(b.joints[1].endSites.size(), 1u);
  EXPECT_EQ(b.joints[1].endSites[0], Eigen::Vector3d(0, 3, 0));
  EXPECT_EQ(b.numFrames(), 2);
  EXPECT_EQ(b.numChannels(), 9);
  EXPECT_DOUBLE_EQ(b.frameTime, 0.0333333);
  EXPECT_EQ(b.frames(1, 8), 9.0);
  Skeleton s = b.skeleton();
  EXPECT_EQ(s.parents, (std::vector<int>{-1, 0}));
}

// A joint without CHANNELS has no columns, starting where the running count is
// (found by fuzzing: tests/data/fuzz/bvh/joint-without-channels.bvh had it at 0), and
// a CHANNELS line after a child joint's is refused: the columns follow the joints.
TEST(BvhParse, ChannelColumnsFollowTheJointsDepthFirst) {
  const std::string head = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n";
  const std::string motion = "MOTION\nFrames: 1\nFrame Time: 0.1\n";
  Bvh b = parseBvh(head + " JOINT Spine\n {\n  OFFSET 0 1 0\n  JOINT Neck\n  {\n   OFFSET 0 1 0\n"
                          "   CHANNELS 1 Zrotation\n   End Site\n   {\n    OFFSET 0 1 0\n   }\n  }\n }\n}\n" +
                       motion + "1 2 3 4\n",
                   "gap.bvh");
  ASSERT_EQ(b.numJoints(), 3);
  EXPECT_EQ(b.joints[1].channels.size(), 0u);
  EXPECT_EQ(b.joints[1].firstChannel, 3);
  EXPECT_EQ(b.joints[2].firstChannel, 3);
  EXPECT_EQ(parseBvh(formatBvh(b), "again.bvh").joints[1].firstChannel, 3);
  const std::string late = head + " JOINT Spine\n {\n  OFFSET 0 1 0\n  JOINT Neck\n  {\n   OFFSET 0 1 0\n"
                                  "   End Site\n   {\n    OFFSET 0 1 0\n   }\n  }\n  CHANNELS 1 Zrotation\n }\n}\n" +
                           motion + "1 2 3 4\n";
  const std::string msg = parseError(late);
  EXPECT_NE(msg.find("bad.bvh:17: CHANNELS of 'Spine' come after its child joint 'Neck'"), std::string::npos) << msg;
}

TEST(BvhParse, LineEndingsCaseAndByteOrderMark) {
  Bvh ref = parseBvh(kSmall, "a.bvh");
  std::string crlf, cr;
  for (char c : std::string(kSmall)) {
    crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    cr += c == '\n' ? '\r' : c;
  }
  std::string lower = withLine(1, "hierarchy");
  for (const std::string& text : {crlf, cr, "\xEF\xBB\xBF" + std::string(kSmall), lower}) {
    Bvh b = parseBvh(text, "b.bvh");
    EXPECT_EQ(b.numJoints(), 2);
    EXPECT_EQ(b.frames, ref.frames);
  }
  // Line numbers count CRLF and CR line breaks once.
  std::string bad = withLine(8, "\t\tOFSET 0 5 0");
  std::string badCrlf;
  for (char c : bad) badCrlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  expectErrorAt(badCrlf, 8, "unknown keyword 'OFSET'");
}

TEST(BvhParse, MalformedInputNamesTheLine) {
  expectErrorAt(withLine(8, "\t\tOFSET 0 5 0"), 8, "unknown keyword 'OFSET'");
  expectErrorAt(withLine(20, "1 2 3 4 5 6 7 8"), 20, "has 8 values, expected 9");
  expectErrorAt(withLine(19, "0 1 2 3 4 5 6 7 8 9"), 19, "has 10 values, expected 9");
  expectErrorAt(withLine(19, "0 1 2 x 4 5 6 7 8"), 19, "'x' is not a number");
  expectErrorAt(withLine(19, "0 1 2 3,5 4 5 6 7 8"), 19, "is not a number");
  expectErrorAt(withLine(8, "\t\tOFFSET 0 five 0"), 8, "'five' is not a number");
  expectErrorAt(withLine(20, "1 2 3 nan 5 6 7 8 9"), 20, "not finite");
  expectErrorAt(withLine(20, "1 2 3 -inf 5 6 7 8 9"), 20, "not finite");
  expectErrorAt(withLine(12, "\t\t\tOFFSET 0 nan 0"), 12, "not finite");
  expectErrorAt(withLine(17, "Frames: 3"), 20, "only 2 frame lines");
  expectErrorAt(withLine(17, "Frames: 1"), 20, "more frame lines");
  expectErrorAt(withLine(17, "Frames: two"), 17, "not a non-negative whole number");
  expectErrorAt(withLine(18, "Frame Time: 0"), 18, "not a positive number");
  expectErrorAt(withLine(18, "Frame Time: -0.1"), 18, "not a positive number");
  expectErrorAt(withLine(18, "Frame Rate: 30"), 18, "expected 'Frame Time:'");
  expectErrorAt(withLine(16, "MOTIONS"), 16, "expected MOTION");
  expectErrorAt(withLine(1, "HIERARCHIE"), 1, "expected HIERARCHY");
  expectErrorAt(withLine(9, "\t\tCHANNELS 3 Zrotation Xrotation"), 10, "is not one of");
  expectErrorAt(withLine(9, "\t\tCHANNELS 7 Zrotation Xrotation"), 9, "not a number from 0 to 6");
  expectErrorAt(withLine(9, "\t\tCHANNELS 3 Zrotation Xrotation Zrotation"), 9, "twice");
  expectErrorAt(withLine(6, "\tJOINT Hips"), 6, "used twice");
  expectErrorAt(withLine(8, nullptr), 13, "has no OFFSET");
  expectErrorAt(withLine(2, "ROOT"), 2, "without a name");
  expectErrorAt(withLine(2, "ROOT Hips {{"), 2, "joint name 'Hips {' contains a brace");
  // Unbalanced braces: a missing '}' runs into MOTION, an extra one is caught before it.
  expectErrorAt(withLine(14, nullptr), 15, "'Hips' opened at line 2 is not closed");
  expectErrorAt(withLine(15, "}\n}"), 16, "without a matching '{'");
  expectErrorAt(withLine(7, "\t{{"), 7, "unexpected '{'");
  // Missing MOTION, truncation inside the hierarchy.
  {
    std::string noMotion;
    std::vector<std::string> ls = lines(kSmall);
    for (int i = 0; i < 15; ++i) noMotion += ls[size_t(i)] + "\n";
    std::string msg = parseError(noMotion);
    EXPECT_NE(msg.find("missing MOTION"), std::string::npos) << msg;
    EXPECT_NE(msg.find("bad.bvh:16: "), std::string::npos) << msg;
    std::string cut = noMotion.substr(0, noMotion.find("\t\tEnd Site"));
    msg = parseError(cut);
    EXPECT_NE(msg.find("file ends inside 'Chest' opened at line 6"), std::string::npos) << msg;
  }
  // Binary data.
  std::string binary = std::string("HIERARCHY\nROOT \0\x01\x02", 17);
  EXPECT_NE(parseError(binary).find("not a text file"), std::string::npos);
  EXPECT_NE(parseError("").find("empty file"), std::string::npos);
  EXPECT_NE(parseError("\x89PNG\r\n\x1a\n").find("expected HIERARCHY"), std::string::npos);
}

TEST(BvhParse, EveryPrefixAndRandomCorruptionFailsCleanly) {
  // Truncated or corrupted files must parse or throw InputError, never hang or crash.
  const std::string full(kSmall);
  int parsed = 0;
  for (size_t n = 0; n <= full.size(); ++n) {
    try {
      parseBvh(full.substr(0, n), "cut.bvh");
      ++parsed;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("cut.bvh"), std::string::npos);
    }
  }
  EXPECT_GE(parsed, 1);
  EXPECT_LE(parsed, 2);  // the whole file, and the file without its last line break
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> pos(0, full.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 2000; ++i) {
    std::string s = full;
    for (int k = 0; k < 1 + i % 4; ++k) s[pos(rng)] = char(byte(rng));
    try {
      parseBvh(s, "noise.bvh");
    } catch (const InputError&) {
    }
  }
  // A header that claims more frames than the file could hold allocates nothing big.
  std::string huge = withLine(17, "Frames: 4000000000000");
  EXPECT_NE(parseError(huge).find("only 2 frame lines"), std::string::npos);
}

TEST(BvhParse, MissingFileIsAnInputError) {
  EXPECT_THROW(readBvh((tempDir() / "does_not_exist.bvh").string()), InputError);
}

// ================================ writing ========================================

TEST(BvhWrite, RoundTripIsExact) {
  SynthOptions o;
  o.unitsPerMetre = 39.37;
  Synth s = makeClip(o);
  std::string path = (tempDir() / "roundtrip.bvh").string();
  writeBvh(path, s.clip);
  Bvh back = readBvh(path);
  ASSERT_EQ(back.numJoints(), s.clip.numJoints());
  for (int j = 0; j < back.numJoints(); ++j) {
    const BvhJoint &a = s.clip.joints[size_t(j)], &b = back.joints[size_t(j)];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.parent, b.parent);
    EXPECT_EQ(a.offset, b.offset);
    EXPECT_EQ(a.channels, b.channels);
    EXPECT_EQ(a.firstChannel, b.firstChannel);
    ASSERT_EQ(a.endSites.size(), b.endSites.size());
    for (size_t e = 0; e < a.endSites.size(); ++e) EXPECT_EQ(a.endSites[e], b.endSites[e]);
  }
  EXPECT_EQ(back.frameTime, s.clip.frameTime);
  EXPECT_EQ(back.frames, s.clip.frames);
  EXPECT_EQ(back.source, path);
  // Text -> clip -> text is a fixed point.
  EXPECT_EQ(formatBvh(parseBvh(formatBvh(back), "x.bvh")), formatBvh(back));
}

TEST(BvhWrite, RefusesNonFiniteValues) {
  Bvh b = parseBvh(kSmall, "small.bvh");
  b.frames(1, 3) = std::nan("");
  std::string path = (tempDir() / "nan.bvh").string();
  EXPECT_THROW(writeBvh(path, b), RuntimeFailure);
  EXPECT_FALSE(fs::exists(path));
}

// ======================== forward kinematics identities ==========================

TEST(BvhForwardKinematics, RestPoseAndRigidBones) {
  Synth s = makeClip(SynthOptions{});
  const Bvh& c = s.clip;
  BvhPose rest = bvhRestPose(c);
  for (int j = 0; j < c.numJoints(); ++j) {
    EXPECT_LT((rest.rotations[size_t(j)] - Eigen::Matrix3d::Identity()).norm(), 1e-15);
    Eigen::Vector3d expected = c.joints[size_t(j)].offset;
    for (int p = c.joints[size_t(j)].parent; p >= 0; p = c.joints[size_t(p)].parent) expected += c.joints[size_t(p)].offset;
    EXPECT_LT((rest.positions.row(j).transpose() - expected).norm(), 1e-12);
  }
  for (int f = 0; f < c.numFrames(); ++f) {
    BvhPose p = bvhForwardKinematics(c, f);
    for (int j = 1; j < c.numJoints(); ++j) {
      int q = c.joints[size_t(j)].parent;
      EXPECT_NEAR((p.positions.row(j) - p.positions.row(q)).norm(), c.joints[size_t(j)].offset.norm(), 1e-12);
      // W_j = W_parent R_j.
      Eigen::Matrix3d R = bvhJointRotation(c, j, c.frames.row(f));
      EXPECT_LT((p.rotations[size_t(j)] - p.rotations[size_t(q)] * R).norm(), 1e-12);
    }
    for (Eigen::Index e = 0; e < p.endSites.rows(); ++e) {
      int j = p.endSiteJoint[size_t(e)];
      EXPECT_NEAR((p.endSites.row(e) - p.positions.row(j)).norm(), c.joints[size_t(j)].endSites[0].norm(), 1e-12);
    }
  }
}

TEST(BvhForwardKinematics, ChannelOrderIsIntrinsic) {
  // "Zrotation Xrotation Yrotation" 10 20 30 means Rz(10) Rx(20) Ry(30) and moves the child.
  Bvh b = parseBvh(kSmall, "small.bvh");
  Eigen::RowVectorXd v = Eigen::RowVectorXd::Zero(9);
  v << 1, 2, 3, 10, 20, 30, 0, 0, 0;
  BvhPose p = bvhForwardKinematics(b, v);
  const double d = M_PI / 180;
  Eigen::Matrix3d R = Eigen::AngleAxisd(10 * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(20 * d, Eigen::Vector3d::UnitX()) *
                      Eigen::AngleAxisd(30 * d, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_LT((p.rotations[0] - R).norm(), 1e-14);
  EXPECT_LT((p.positions.row(0) - Eigen::RowVector3d(1, 2, 3)).norm(), 1e-14);
  EXPECT_LT((p.positions.row(1).transpose() - (Eigen::Vector3d(1, 2, 3) + R * Eigen::Vector3d(0, 5, 0))).norm(), 1e-14);
  EXPECT_LT((eulerToMatrix(Eigen::Vector3d(10, 20, 30) * d, "ZXY") - R).norm(), 1e-14);
}

TEST(ForwardKinematics, Identities) {
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  Eigen::Vector3d t(0.3, -0.1, 2.0);
  // Zero pose: the rest joints, shifted.
  JointTransforms zero = forwardKinematics(sk.parents, J, RowMatrixXd(RowMatrixXd::Zero(24, 3)), t);
  for (int j = 0; j < 24; ++j) {
    EXPECT_LT((zero.positions.row(j) - J.row(j) - t.transpose()).norm(), 1e-15);
    EXPECT_LT((zero.rotations[size_t(j)] - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  }
  std::mt19937 rng(3);
  RowMatrixXd aa(24, 3);
  std::vector<Eigen::Matrix3d> R(24);
  for (int j = 0; j < 24; ++j) {
    R[size_t(j)] = randomRotation(rng, 2.5);
    aa.row(j) = matrixToAxisAngle(R[size_t(j)]).transpose();
  }
  JointTransforms a = forwardKinematics(sk.parents, J, aa, t);
  JointTransforms m = forwardKinematics(sk.parents, J, R, t);
  for (int j = 0; j < 24; ++j) {
    EXPECT_LT((a.positions.row(j) - m.positions.row(j)).norm(), 1e-12);
    int p = sk.parents[size_t(j)];
    if (p < 0) {
      EXPECT_LT((a.positions.row(0) - J.row(0) - t.transpose()).norm(), 1e-15);
      continue;
    }
    // G_j = G_p [R_j, J_j - J_p]: bone lengths are kept, and the bone turns with the parent.
    Eigen::Vector3d bone = (J.row(j) - J.row(p)).transpose();
    Eigen::Vector3d posed = (a.positions.row(j) - a.positions.row(p)).transpose();
    EXPECT_LT((posed - a.rotations[size_t(p)] * bone).norm(), 1e-12);
    EXPECT_LT((a.rotations[size_t(j)] - a.rotations[size_t(p)] * R[size_t(j)]).norm(), 1e-12);
  }
  // Turning the root turns the whole posed figure about the root joint.
  Eigen::Matrix3d Q = randomRotation(rng, 3.0);
  std::vector<Eigen::Matrix3d> R2 = R;
  R2[0] = Q * R[0];
  JointTransforms b = forwardKinematics(sk.parents, J, R2, t);
  for (int j = 0; j < 24; ++j)
    EXPECT_LT((b.positions.row(j) - b.positions.row(0) - (Q * (m.positions.row(j) - m.positions.row(0)).transpose()).transpose()).norm(), 1e-12);
  // The Motion overload reads poses and trans rows.
  Motion mo;
  mo.skeleton = sk;
  mo.poses = RowMatrixXd::Zero(2, 72);
  mo.trans = RowMatrixXd::Zero(2, 3);
  for (int j = 0; j < 24; ++j) mo.poses.block<1, 3>(1, 3 * j) = aa.row(j);
  mo.trans.row(1) = t.transpose();
  JointTransforms c = forwardKinematics(mo, J, 1);
  EXPECT_LT((c.positions - a.positions).norm(), 1e-12);
}

// ============================== joint maps =======================================

TEST(JointMap, ParsesAndRejectsBadEntries) {
  JointMap m = parseJointMap(R"({"scale": 0.05, "up": "z", "joints": {"pelvis": "Hips", "left_hip": ["A", "B"], "spine2": null}})",
                             "m.json");
  EXPECT_EQ(m.scale, 0.05);
  EXPECT_EQ(m.up, 'z');
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_EQ(m.joints[1].target, "left_hip");
  EXPECT_EQ(m.joints[1].bvh, (std::vector<std::string>{"A", "B"}));
  auto err = [](const std::string& json) {
    try {
      parseJointMap(json, "m.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(err(R"({"scale": 1, "joints": {}, "upp": "y"})").find("m.json: entry 'upp': unknown key (did you mean 'up'?)"), std::string::npos);
  EXPECT_NE(err(R"({"joints": {}})").find("entry 'scale'"), std::string::npos);
  EXPECT_NE(err(R"({"scale": -1, "joints": {}})").find("entry 'scale'"), std::string::npos);
  EXPECT_NE(err(R"({"scale": 1, "up": "x", "joints": {}})").find("entry 'up'"), std::string::npos);
  EXPECT_NE(err(R"({"scale": 1, "joints": {"pelvis": 3}})").find("entry 'joints.pelvis'"), std::string::npos);
  EXPECT_NE(err(R"({"scale": 1, "joints": {"pelvis": []}})").find("entry 'joints.pelvis'"), std::string::npos);
  EXPECT_NE(err(R"({"scale": 1, "joints": )").find("m.json: invalid JSON"), std::string::npos);
}

TEST(JointMap, ResolveNamesTheFileAndKey) {
  Synth s = makeClip(SynthOptions{});
  const Skeleton& sk = smplSkeleton();
  auto err = [&](const std::string& joints) {
    try {
      resolveJointMap(s.clip, parseJointMap(R"({"scale": 1, "joints": {)" + joints + "}}", "m.json"), sk);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(err(R"("pelvis": "b_pelvis")"), "(no error)");
  EXPECT_NE(err(R"("pelvis": "b_pelvis", "left_hipp": "b_left_hip")")
                .find("m.json: entry 'joints.left_hipp': 'left_hipp' is not a joint of the target skeleton (did you mean 'left_hip'?)"),
            std::string::npos);
  EXPECT_NE(err(R"("pelvis": "b_pelvis", "left_hip": "b_left_hipp")").find("m.json: entry 'joints.left_hip': 'b_left_hipp' is not a joint of synthetic.bvh"),
            std::string::npos);
  EXPECT_NE(err(R"("pelvis": "b_pelvis", "left_hip": ["X", "Y"])").find("none of 'X', 'Y'"), std::string::npos);
  EXPECT_NE(err(R"("pelvis": "b_pelvis", "left_hip": "b_left_hip", "right_hip": "b_left_hip")").find("already mapped to 'left_hip'"),
            std::string::npos);
  EXPECT_NE(err(R"("left_hip": "b_left_hip")").find("root 'pelvis' must be mapped"), std::string::npos);
  EXPECT_NE(err(R"("pelvis": "b_pelvis", "left_knee": "b_left_hip", "left_hip": "b_left_knee")").find("is not below"), std::string::npos);
}

// ================================ conversion =====================================

TEST(BvhToSmpl, TPoseClipGivesBackTheSameAngles) {
  // A clip whose rest pose is the target's own T-pose, in metres: the conversion is
  // the identity on joint angles and on the root path.
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  SynthOptions o;
  o.tpose = true;
  Synth s = makeClip(o);
  JointMap map = loadJointMap(writeMap(s, 1.0, "y", "tpose.json"));
  Motion m = bvhToSmpl(s.clip, map, sk, J);
  ASSERT_EQ(m.numFrames(), s.clip.numFrames());
  EXPECT_EQ(m.poses.cols(), 72);
  EXPECT_NEAR(m.fps, 120.0, 1e-9);
  for (int f = 0; f < m.numFrames(); ++f) {
    BvhPose p = bvhForwardKinematics(s.clip, f);
    for (int j = 0; j < 24; ++j) {
      Eigen::Matrix3d expected = bvhJointRotation(s.clip, s.clip.find(s.bvhName[size_t(j)]), s.clip.frames.row(f));
      Eigen::Matrix3d got = axisAngleToMatrix(m.poses.block<1, 3>(f, 3 * j).transpose());
      EXPECT_LT((got - expected).norm(), 1e-9) << sk.names[size_t(j)] << " frame " << f;
    }
    EXPECT_LT((m.trans.row(f) + J.row(0) - p.positions.row(0)).norm(), 1e-12);
  }
}

TEST(BvhToSmpl, BoneDirectionsMatchForAnotherRestPoseAndUnit) {
  // Arms down 70 degrees, elbows bent, legs apart, random bone lengths, turned 25
  // degrees, in inches: every mapped bone of the converted SMPL figure points where
  // the clip's does.
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  SynthOptions o;
  o.unitsPerMetre = 1 / 0.0254;
  Synth s = makeClip(o);
  std::string bvhPath = (tempDir() / "nontpose.bvh").string();
  writeBvh(bvhPath, s.clip);
  Bvh clip = readBvh(bvhPath);
  JointMap map = loadJointMap(writeMap(s, 0.0254, "y", "nontpose.json"));
  ResolvedJointMap r = resolveJointMap(clip, map, sk);

  BvhToSmplOptions plain;
  plain.scaleTranslationToTarget = false;
  Motion m = bvhToSmpl(clip, map, sk, J, plain);
  int bones = 0;
  double err = boneDirectionError(clip, m, J, r, Eigen::Matrix3d::Identity(), &bones);
  EXPECT_LT(err, 1e-6);
  EXPECT_EQ(bones, 23);
  // The root is where the clip's root is, in metres.
  for (int f = 0; f < m.numFrames(); ++f) {
    BvhPose p = bvhForwardKinematics(clip, f);
    EXPECT_LT((m.trans.row(f) + J.row(0) - 0.0254 * p.positions.row(0)).norm(), 1e-9);
  }
  // The default scales the root path by the ratio of leg lengths (the chain pelvis -
  // hip - knee - ankle - foot at rest); directions do not change.
  Motion scaled = bvhToSmpl(clip, map, sk, J);
  BvhPose rest = bvhRestPose(clip);
  double lenT = 0, lenB = 0;
  for (int j : {10, 7, 4, 1}) {  // J's lowest joint is left_foot
    int p = sk.parents[size_t(j)];
    lenT += (J.row(j) - J.row(p)).norm();
    lenB += 0.0254 * (rest.positions.row(r.bvhJoint[size_t(j)]) - rest.positions.row(r.bvhJoint[size_t(p)])).norm();
  }
  double ratio = lenT / lenB;
  EXPECT_GT(std::abs(ratio - 1), 0.01);  // the test clip's legs really are of another length
  EXPECT_LT((scaled.poses - m.poses).norm(), 1e-12);
  for (int f = 0; f < m.numFrames(); ++f)
    EXPECT_LT((scaled.trans.row(f) + J.row(0) - ratio * (m.trans.row(f) + J.row(0))).norm(), 1e-9);
}

TEST(BvhToSmpl, ZUpFileGivesTheSameMotion) {
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  SynthOptions o;
  o.unitsPerMetre = 100;
  Synth s = makeClip(o);
  Motion y = bvhToSmpl(s.clip, loadJointMap(writeMap(s, 0.01, "y", "y.json")), sk, J);
  Bvh zclip = toZUp(s.clip);
  Motion z = bvhToSmpl(zclip, loadJointMap(writeMap(s, 0.01, "z", "z.json")), sk, J);
  ASSERT_EQ(z.numFrames(), y.numFrames());
  for (int f = 0; f < y.numFrames(); ++f) {
    for (int j = 0; j < 24; ++j)
      EXPECT_LT((axisAngleToMatrix(z.poses.block<1, 3>(f, 3 * j).transpose()) -
                 axisAngleToMatrix(y.poses.block<1, 3>(f, 3 * j).transpose())).norm(), 1e-9);
    EXPECT_LT((z.trans.row(f) - y.trans.row(f)).norm(), 1e-9);
  }
}

TEST(BvhToSmpl, SkippedAndMergedJointsCompose) {
  // CMU-like tree: no spine2 (SMPL's spine2 stays at zero and spine1 -> spine3 is one
  // bone), zero-offset joints with their own rotations before the hands (the chain's
  // rotations compose), and LHipJoint/lowerneck-like joints.
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  SynthOptions o;
  o.cmuLike = true;
  o.unitsPerMetre = 17.7;
  Synth s = makeClip(o);
  EXPECT_EQ(s.bvhName[6], "");
  JointMap map = loadJointMap(writeMap(s, 1 / 17.7, "y", "cmulike.json"));
  ResolvedJointMap r = resolveJointMap(s.clip, map, sk);
  EXPECT_EQ(r.bvhJoint[6], -1);
  Motion m = bvhToSmpl(s.clip, map, sk, J);
  int bones = 0;
  EXPECT_LT(boneDirectionError(s.clip, m, J, r, Eigen::Matrix3d::Identity(), &bones), 1e-6);
  EXPECT_EQ(bones, 22);
  for (int f = 0; f < m.numFrames(); ++f) EXPECT_LT((m.poses.block<1, 3>(f, 3 * 6)).norm(), 1e-12);

  // A rotating joint where chains part (lowerneck under spine3, which also carries
  // the collars) moves the neck joint, but every bone from the neck on still matches.
  o.rotateLowerNeck = true;
  Synth s2 = makeClip(o);
  Motion m2 = bvhToSmpl(s2.clip, map, sk, J);
  EXPECT_LT(boneDirectionError(s2.clip, m2, J, r, Eigen::Matrix3d::Identity(), &bones, std::set<int>{12}), 1e-6);
  EXPECT_EQ(bones, 21);
  EXPECT_GT(boneDirectionError(s2.clip, m2, J, r, Eigen::Matrix3d::Identity(), &bones), 1e-3);
}

TEST(BvhToSmpl, Resampling) {
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  SynthOptions o;
  o.frames = 41;
  o.frameTime = 1.0 / 120;
  Synth s = makeClip(o);
  JointMap map = loadJointMap(writeMap(s, 1.0, "y", "resample.json"));
  Motion full = bvhToSmpl(s.clip, map, sk, J);
  BvhToSmplOptions at30;
  at30.targetFps = 30;
  Motion m30 = bvhToSmpl(s.clip, map, sk, J, at30);
  EXPECT_EQ(m30.fps, 30.0);
  ASSERT_EQ(m30.numFrames(), 11);  // 40 frames of 1/120 s = 1/3 s
  for (int k = 0; k < m30.numFrames(); ++k) {
    EXPECT_LT((m30.trans.row(k) - full.trans.row(4 * k)).norm(), 1e-12);
    for (int j = 0; j < 24; ++j)
      EXPECT_LT((axisAngleToMatrix(m30.poses.block<1, 3>(k, 3 * j).transpose()) -
                 axisAngleToMatrix(full.poses.block<1, 3>(4 * k, 3 * j).transpose())).norm(), 1e-9);
  }
  // 50 fps falls between source frames: each rotation lies on the arc between its
  // neighbours, the translation on the segment.
  BvhToSmplOptions at50;
  at50.targetFps = 50;
  Motion m50 = bvhToSmpl(s.clip, map, sk, J, at50);
  ASSERT_EQ(m50.numFrames(), 17);  // floor(1/3 * 50) + 1
  for (int k = 0; k < m50.numFrames(); ++k) {
    double u = k * 120.0 / 50.0;
    int i0 = int(std::floor(u)), i1 = std::min(i0 + 1, 40);
    for (int j = 0; j < 24; ++j) {
      Eigen::Quaterniond q = axisAngleToQuaternion(m50.poses.block<1, 3>(k, 3 * j).transpose());
      Eigen::Quaterniond a = axisAngleToQuaternion(full.poses.block<1, 3>(i0, 3 * j).transpose());
      Eigen::Quaterniond b = axisAngleToQuaternion(full.poses.block<1, 3>(i1, 3 * j).transpose());
      EXPECT_NEAR(a.angularDistance(q) + q.angularDistance(b), a.angularDistance(b), 1e-9);
    }
    Eigen::RowVector3d expected = (1 - (u - i0)) * full.trans.row(i0) + (u - i0) * full.trans.row(i1);
    EXPECT_LT((m50.trans.row(k) - expected).norm(), 1e-12);
  }
  BvhToSmplOptions bad;
  bad.targetFps = -5;
  EXPECT_THROW(bvhToSmpl(s.clip, map, sk, J, bad), InputError);
}

TEST(BvhToSmpl, RejectsBadInput) {
  const Skeleton& sk = smplSkeleton();
  Synth s = makeClip(SynthOptions{});
  JointMap map = loadJointMap(writeMap(s, 1.0, "y", "bad.json"));
  EXPECT_THROW(bvhToSmpl(s.clip, map, sk, RowMatrixXd::Zero(23, 3)), InputError);
  RowMatrixXd J = smplTPose();
  J(3, 1) = std::nan("");
  EXPECT_THROW(bvhToSmpl(s.clip, map, sk, J), InputError);
  Bvh empty = s.clip;
  empty.frames.resize(0, empty.numChannels());
  EXPECT_THROW(bvhToSmpl(empty, map, sk, smplTPose()), InputError);
}

// ============================ the real CMU clip ==================================

TEST(BvhToSmpl, CmuClipIsPlausible) {
  const std::string path = std::string(TRJ_SHARED_DATA) + "/motions/cmu_131_03.bvh";
  if (!fs::exists(path)) GTEST_SKIP() << path << " is not on this machine";
  const Skeleton& sk = smplSkeleton();
  const RowMatrixXd J = smplTPose();
  Bvh clip = readBvh(path);
  EXPECT_EQ(clip.numJoints(), 31);
  EXPECT_NEAR(clip.fps(), 120.0, 0.01);
  JointMap map = loadJointMap(std::string(TRJ_SOURCE_DIR) + "/configs/joint_maps/cmu.json");
  ResolvedJointMap r = resolveJointMap(clip, map, sk);

  BvhToSmplOptions opt;
  opt.targetFps = 30;
  Motion m = bvhToSmpl(clip, map, sk, J, opt);
  const int N = m.numFrames();
  const double duration = (clip.numFrames() - 1) * clip.frameTime;
  EXPECT_EQ(N, int(std::floor(duration * 30 + 1e-9)) + 1);

  // The clip's own figure, in metres: height at rest (lowest to highest joint or
  // end site), and the root's height above the lowest point of each frame.
  BvhPose rest = bvhRestPose(clip);
  double lo = 1e9, hi = -1e9;
  for (Eigen::Index j = 0; j < rest.positions.rows(); ++j) lo = std::min(lo, rest.positions(j, 1)), hi = std::max(hi, rest.positions(j, 1));
  for (Eigen::Index e = 0; e < rest.endSites.rows(); ++e) lo = std::min(lo, rest.endSites(e, 1)), hi = std::max(hi, rest.endSites(e, 1));
  const double restHeight = (hi - lo) * map.scale;
  std::vector<double> bvhRoot;
  for (int f = 0; f < clip.numFrames(); ++f) {
    BvhPose p = bvhForwardKinematics(clip, f);
    double low = std::min(p.positions.col(1).minCoeff(), p.endSites.col(1).minCoeff());
    bvhRoot.push_back((p.positions(0, 1) - low) * map.scale);
  }
  auto quantile = [](std::vector<double> v, double q) {
    std::sort(v.begin(), v.end());
    return v[size_t(q * double(v.size() - 1))];
  };
  const double rootHeight = quantile(bvhRoot, 0.5);

  // The converted SMPL figure over the motion, the lowest point of all frames put
  // on the floor: per frame, its lowest foot joint (ankles, feet) and its head.
  std::vector<JointTransforms> fk;
  double lowest = 1e9;
  for (int f = 0; f < N; ++f) {
    fk.push_back(forwardKinematics(m, J, f));
    lowest = std::min(lowest, fk.back().positions.col(1).minCoeff());
  }
  const int feet[] = {7, 8, 10, 11};
  std::vector<double> footHeight, headHeight;
  for (int f = 0; f < N; ++f) {
    double foot = 1e9;
    for (int j : feet) foot = std::min(foot, fk[size_t(f)].positions(j, 1) - lowest);
    footHeight.push_back(foot);
    headHeight.push_back(fk[size_t(f)].positions(15, 1) - fk[size_t(f)].positions.col(1).minCoeff());
  }
  const double footMin = quantile(footHeight, 0), footMed = quantile(footHeight, 0.5),
               foot90 = quantile(footHeight, 0.9), footMax = quantile(footHeight, 1);
  const double height = quantile(headHeight, 0.5);
  Eigen::RowVector3d disp = m.trans.row(N - 1) - m.trans.row(0);
  Eigen::Vector3d facing0 = fk[0].rotations[0] * Eigen::Vector3d::UnitZ();
  facing0.y() = 0;
  facing0.normalize();
  const double forward = disp.dot(facing0.transpose());
  const double horizontal = std::hypot(disp.x(), disp.z());

  // Single-link bones (no rotating joint in between) must match the clip exactly.
  {
    Motion full = bvhToSmpl(clip, map, sk, J);
    double worst = 0;
    const std::pair<int, int> bones[] = {{1, 4},   {4, 7},   {7, 10},  {2, 5},   {5, 8},   {8, 11},  {3, 9},
                                         {12, 15}, {13, 16}, {16, 18}, {18, 20}, {20, 22}, {14, 17}, {17, 19},
                                         {19, 21}, {21, 23}};
    for (int f = 0; f < full.numFrames(); f += 7) {
      JointTransforms s = forwardKinematics(full, J, f);
      BvhPose b = bvhForwardKinematics(clip, f);
      for (auto [t, k] : bones) {
        Eigen::Vector3d db = (b.positions.row(r.bvhJoint[size_t(k)]) - b.positions.row(r.bvhJoint[size_t(t)])).transpose();
        Eigen::Vector3d ds = (s.positions.row(k) - s.positions.row(t)).transpose();
        worst = std::max(worst, (ds.normalized() - db.normalized()).norm());
      }
    }
    EXPECT_LT(worst, 1e-6);
  }

  std::printf("cmu_131_03: %d frames at %.1f fps (%.2f s) -> %d frames at 30 fps\n", clip.numFrames(), clip.fps(),
              duration, N);
  std::printf("  BVH figure (scale %.6f m/unit): %.3f m tall at rest (joints and end sites), root %.3f m above the "
              "lowest point (median frame)\n", map.scale, restHeight, rootHeight);
  std::printf("  SMPL figure: head joint %.3f m above its lowest joint (median frame)\n", height);
  std::printf("  root displacement %.3f m horizontal (%.3f m along the initial facing), %.3f m vertical\n", horizontal,
              forward, disp.y());
  std::printf("  lowest foot joint per frame above the floor: min %.3f, median %.3f, 90%% %.3f, max %.3f m\n", footMin,
              footMed, foot90, footMax);

  EXPECT_GT(forward, 1.0);
  EXPECT_GT(rootHeight, 0.8);
  EXPECT_LT(rootHeight, 1.1);
  EXPECT_GT(restHeight, 1.3);
  EXPECT_LT(restHeight, 1.9);
  EXPECT_GT(height, 1.4);
  EXPECT_LT(height, 1.9);
  EXPECT_LT(footMed, 0.05);
  EXPECT_LT(foot90, 0.08);
}
