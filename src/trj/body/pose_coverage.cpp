#include "trj/body/pose_coverage.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>

#include "trj/body/anatomy.hpp"
#include "trj/body/procedural_motion.hpp"
#include "trj/body/rotation.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/core/error.hpp"
#include "trj/core/random.hpp"

namespace trj {

using namespace anatomy;

namespace {

constexpr double kDeg = M_PI / 180.0;

}  // namespace

// The anatomical ranges, degrees, in body/anatomy.hpp's conventions. Sources:
// the usual clinical ranges of motion (e.g. the AAOS tables: hip flexion 120,
// extension 20-30, abduction 45, rotation 40-45; knee flexion 135-150; shoulder
// elevation 180 counting the shoulder girdle, horizontal adduction 130 from the
// T-pose; elbow 145-150; trunk flexion 80-90, extension 25-30, lateral flexion 35,
// rotation 45; cervical flexion 45-50, extension 60, lateral 45, rotation 70-80,
// spread over SMPL's neck and head joints, which mocap converts independently;
// shoulder internal rotation 70, external 90, taken as +-90 about the arm),
// kept a little inside them where the built-in body's skinning folds badly.
// The distal joints' ranges and the minor axes (ankle turn, toe turn, collar
// twist, the elbow's hinge axis and twist, the hands) go beyond anatomy on
// purpose: a mocap skeleton's joint frames differ from SMPL's, so its converted
// angles carry offsets that no body makes (CMU 131_03 through the shipped joint
// map: the elbow hinge 29 degrees off SMPL's, collars 5-14 degrees, hands 7,
// ankles to 49 dorsiflexion, toes to 50, wrists 50 of deviation). A model that
// never saw a joint move treats any such value as noise it was never taught.
// The shoulder's `forward` swing behind the body (negative) is scaled by the arm's
// elevation (shoulderAzimuth): its -120 reach -40 for a level arm and -180 for one
// straight down,
// since a hanging arm may lean behind the body in any direction (CMU 131_03's
// walking arms hang 76-88 degrees down, 100-160 degrees behind the shoulder line).
const std::vector<JointRange>& jointRanges() {
  static const std::vector<JointRange> ranges = {
      {"spine", false, {"spine1", "spine2", "spine3"},
       {{"lean", -30, 90}, {"bend", -40, 40}, {"twist", -45, 45}}},
      {"neck", false, {"neck"}, {{"flex", -40, 50}, {"bend", -35, 35}, {"turn", -60, 60}}},
      {"head", false, {"head"}, {{"flex", -30, 30}, {"bend", -25, 25}, {"turn", -40, 40}}},
      {"hip", true, {"left_hip"}, {{"flex", -25, 120}, {"abduct", -25, 50}, {"twist", -40, 40}}},
      {"knee", true, {"left_knee"}, {{"flex", 0, 145}}},
      {"ankle", true, {"left_ankle"}, {{"plantar", -45, 45}, {"roll", -30, 30}, {"turn", -35, 35}}},
      {"toes", true, {"left_foot"}, {{"flex", -45, 45}, {"turn", -20, 20}}},
      {"collar", true, {"left_collar"}, {{"elevate", -10, 30}, {"protract", -20, 25}, {"twist", -15, 15}}},
      {"shoulder", true, {"left_shoulder"}, {{"elevate", -90, 90}, {"forward", -120, 130}, {"twist", -90, 90}}},
      {"elbow", true, {"left_elbow"}, {{"flex", 0, 145}, {"axis", -45, 45}, {"twist", -30, 30}}},
      {"wrist", true, {"left_wrist"}, {{"flex", -75, 75}, {"deviate", -50, 50}, {"twist", -80, 80}}},
      {"hand", true, {"left_hand"}, {{"flex", -25, 25}, {"deviate", -20, 20}}},
  };
  return ranges;
}

int coverageDofCount() {
  int n = 0;
  for (const JointRange& g : jointRanges()) n += int(g.dofs.size()) * (g.sided ? 2 : 1);
  return n;
}

namespace {

/// Offsets of each group's (and side's) angles in the flat angle vector.
struct Layout {
  std::map<std::string, int> offset;  // "hip.left", "hip.right", "spine"
  static const Layout& get() {
    static const Layout l = [] {
      Layout out;
      int k = 0;
      for (const JointRange& g : jointRanges()) {
        if (g.sided) {
          out.offset[g.name + ".left"] = k;
          k += int(g.dofs.size());
          out.offset[g.name + ".right"] = k;
          k += int(g.dofs.size());
        } else {
          out.offset[g.name] = k;
          k += int(g.dofs.size());
        }
      }
      return out;
    }();
    return l;
  }
  int at(const std::string& key) const { return offset.at(key); }
};

/// Lower and upper limits of every angle, radians, in the flat layout.
void limits(Eigen::VectorXd& lo, Eigen::VectorXd& hi) {
  lo.resize(coverageDofCount());
  hi.resize(coverageDofCount());
  int k = 0;
  for (const JointRange& g : jointRanges())
    for (int copy = 0; copy < (g.sided ? 2 : 1); ++copy)
      for (const DofRange& d : g.dofs) {
        lo[k] = d.lo * kDeg;
        hi[k] = d.hi * kDeg;
        ++k;
      }
}

}  // namespace

double shoulderAzimuth(double elevate, double forward) {
  if (forward >= 0) return forward;
  const double down = std::max(0.0, -std::sin(elevate));
  return forward * (1 + 3.5 * down * down) / 3;
}

Eigen::VectorXd anatomicalPose(const Eigen::VectorXd& a) {
  TRJ_ASSERT(a.size() == coverageDofCount(), "anatomicalPose: wrong number of angles");
  const Layout& L = Layout::get();
  std::array<Eigen::Matrix3d, kJoints> R;
  R.fill(Eigen::Matrix3d::Identity());
  auto v = [&](const std::string& key, int i) { return a[L.at(key) + i]; };
  setSpine(R, v("spine", 0), v("spine", 1), v("spine", 2));
  R[neck] = spineRot(v("neck", 0), v("neck", 1), v("neck", 2));
  R[head] = spineRot(v("head", 0), v("head", 1), v("head", 2));
  for (const Side* s : {&kLeft, &kRight}) {
    const std::string side = s->sg > 0 ? ".left" : ".right";
    R[s->hip] = hipRot(*s, v("hip" + side, 0), v("hip" + side, 1), v("hip" + side, 2));
    R[s->knee] = kneeRot(v("knee" + side, 0));
    R[s->ankle] = ankleRot(*s, v("ankle" + side, 0), v("ankle" + side, 1), v("ankle" + side, 2));
    R[s->foot] = toeRot(*s, v("toes" + side, 0), v("toes" + side, 1));
    R[s->collar] = collarRot(*s, v("collar" + side, 0), v("collar" + side, 1), v("collar" + side, 2));
    R[s->shoulder] = shoulderDirRot(*s, v("shoulder" + side, 0), shoulderAzimuth(v("shoulder" + side, 0), v("shoulder" + side, 1)),
                                    v("shoulder" + side, 2));
    R[s->elbow] = elbowRot(*s, v("elbow" + side, 0), v("elbow" + side, 1), v("elbow" + side, 2));
    R[s->wrist] = wristRot(*s, v("wrist" + side, 0), v("wrist" + side, 1), v("wrist" + side, 2));
    R[s->hand] = handRot(*s, v("hand" + side, 0), v("hand" + side, 1));
  }
  Eigen::VectorXd pose(3 * kJoints);
  for (int j = 0; j < kJoints; ++j) pose.segment<3>(3 * j) = matrixToAxisAngle(R[size_t(j)]);
  return pose;
}

std::vector<std::string> sweepNames() {
  std::vector<std::string> names;
  for (const JointRange& g : jointRanges()) names.push_back("sweep_" + g.name);
  return names;
}

namespace {

/// Key poses of named templates, as (angle key, dof index, degrees). Sided keys
/// name the side; templates are mirrored at random by the caller.
struct TemplateAngle {
  const char* key;
  int dof;
  double deg;
};
const std::vector<std::pair<const char*, std::vector<TemplateAngle>>>& templates() {
  static const std::vector<std::pair<const char*, std::vector<TemplateAngle>>> t = {
      {"kneel", {{"hip.left", 0, 85}, {"knee.left", 0, 95}, {"hip.right", 0, -5}, {"knee.right", 0, 100},
                 {"ankle.right", 0, 40}, {"toes.right", 0, -30}, {"spine", 0, 10}}},
      {"squat", {{"hip.left", 0, 110}, {"hip.right", 0, 110}, {"knee.left", 0, 135}, {"knee.right", 0, 135},
                 {"hip.left", 1, 20}, {"hip.right", 1, 20}, {"ankle.left", 0, -20}, {"ankle.right", 0, -20},
                 {"spine", 0, 35}, {"shoulder.left", 1, 80}, {"shoulder.right", 1, 80}}},
      {"lunge", {{"hip.left", 0, 80}, {"knee.left", 0, 90}, {"hip.right", 0, -20}, {"knee.right", 0, 40},
                 {"ankle.left", 0, -15}, {"spine", 0, 5}}},
      {"sit", {{"hip.left", 0, 90}, {"hip.right", 0, 90}, {"knee.left", 0, 90}, {"knee.right", 0, 90},
               {"spine", 0, 10}, {"shoulder.left", 0, -70}, {"shoulder.right", 0, -70}}},
      {"leg_raise", {{"hip.left", 0, 100}, {"knee.left", 0, 20}, {"spine", 0, -5}}},
      {"arms_overhead", {{"shoulder.left", 0, 85}, {"shoulder.right", 0, 85}, {"elbow.left", 0, 10},
                         {"elbow.right", 0, 10}, {"collar.left", 0, 25}, {"collar.right", 0, 25}}},
      {"arms_across", {{"shoulder.left", 1, 120}, {"shoulder.right", 1, 110}, {"shoulder.left", 0, -15},
                       {"shoulder.right", 0, -25}, {"elbow.left", 0, 50}, {"elbow.right", 0, 50},
                       {"collar.left", 1, 20}, {"collar.right", 1, 20}}},
      {"reach_up", {{"shoulder.left", 0, 88}, {"shoulder.left", 1, 30}, {"collar.left", 0, 30},
                    {"shoulder.right", 0, -75}, {"spine", 1, -15}}},
      {"hand_to_head", {{"shoulder.left", 0, 20}, {"shoulder.left", 1, 60}, {"elbow.left", 0, 140},
                        {"shoulder.left", 2, -40}, {"neck", 1, 15}, {"head", 1, 10}}},
      {"bend_forward", {{"spine", 0, 85}, {"hip.left", 0, 40}, {"hip.right", 0, 40}, {"shoulder.left", 0, -75},
                        {"shoulder.right", 0, -75}, {"neck", 0, 20}}},
      {"bend_back", {{"spine", 0, -28}, {"neck", 0, -40}, {"shoulder.left", 0, 40}, {"shoulder.right", 0, 40}}},
      {"side_bend", {{"spine", 1, 38}, {"shoulder.right", 0, 80}, {"shoulder.left", 0, -70}, {"neck", 1, 20}}},
      {"twist", {{"spine", 2, 45}, {"neck", 2, 40}, {"shoulder.left", 1, 70}, {"shoulder.right", 1, -20},
                 {"elbow.left", 0, 80}, {"elbow.right", 0, 80}}},
      {"head_turn", {{"neck", 2, 55}, {"head", 2, 35}, {"neck", 0, 15}}},
      {"look_up", {{"neck", 0, -38}, {"head", 0, -25}, {"spine", 0, -10}}},
  };
  return t;
}

/// Keys with their side swapped ("hip.left" <-> "hip.right"); the sign of the
/// angles stays, since anatomy.hpp's angles are already mirror-symmetric, except
/// the unsided groups' left-right angles (bend, twist, turn), which flip.
std::string mirrored(const std::string& key) {
  auto swap = [&](const std::string& a, const std::string& b) {
    auto p = key.find(a);
    return p == std::string::npos ? std::string() : key.substr(0, p) + b;
  };
  if (std::string m = swap(".left", ".right"); !m.empty()) return m;
  if (std::string m = swap(".right", ".left"); !m.empty()) return m;
  return key;
}

/// Monotone cubic interpolation (Fritsch-Carlson) of one coordinate through keys
/// (times ts, values ys), evaluated at t: C1, and never outside the range of two
/// neighbouring keys.
double monotoneCubic(const std::vector<double>& ts, const std::vector<double>& ys, double t) {
  const size_t n = ts.size();
  if (t <= ts.front()) return ys.front();
  if (t >= ts.back()) return ys.back();
  size_t k = size_t(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin()) - 1;
  auto slope = [&](size_t i) { return (ys[i + 1] - ys[i]) / (ts[i + 1] - ts[i]); };
  auto tangent = [&](size_t i) {
    if (i == 0 || i + 1 == n) return 0.0;  // start and end at rest velocity
    const double d0 = slope(i - 1), d1 = slope(i);
    if (d0 * d1 <= 0) return 0.0;
    const double w0 = 2 * (ts[i + 1] - ts[i]) + (ts[i] - ts[i - 1]), w1 = (ts[i + 1] - ts[i]) + 2 * (ts[i] - ts[i - 1]);
    return (w0 + w1) / (w0 / d0 + w1 / d1);  // weighted harmonic mean
  };
  const double h = ts[k + 1] - ts[k], u = (t - ts[k]) / h;
  const double m0 = tangent(k), m1 = tangent(k + 1);
  const double h00 = (1 + 2 * u) * (1 - u) * (1 - u), h10 = u * (1 - u) * (1 - u), h01 = u * u * (3 - 2 * u),
               h11 = u * u * (u - 1);
  return h00 * ys[k] + h10 * h * m0 + h01 * ys[k + 1] + h11 * h * m1;
}

Motion poseMotion(const std::string& name, const RowMatrixXd& angles, double fps) {
  Motion m;
  m.skeleton = smplSkeleton();
  m.fps = fps;
  m.name = name;
  m.category = name;
  m.poses.resize(angles.rows(), 3 * kJoints);
  for (Eigen::Index t = 0; t < angles.rows(); ++t) m.poses.row(t) = anatomicalPose(angles.row(t).transpose()).transpose();
  m.trans = groundedTranslation(m.poses);
  TRJ_ASSERT(m.poses.allFinite() && m.trans.allFinite(), "coverage motion is not finite");
  return m;
}

Motion coverage(const CoverageOptions& o) {
  Rng r(o.seed * 0x9E3779B97F4A7C15ULL + 0x5DEECE66DULL);
  const int D = coverageDofCount();
  const Layout& L = Layout::get();
  Eigen::VectorXd lo, hi;
  limits(lo, hi);
  const double duration = (o.frames - 1) / o.fps;
  const double tempo = o.tempo * r.uniform(0.75, 1.3);

  // Key poses.
  std::vector<double> times{0.0};
  std::vector<Eigen::VectorXd> keys{Eigen::VectorXd::Zero(D)};
  while (times.back() < duration) {
    times.push_back(times.back() + r.uniform(0.5, 1.5) / tempo);
    Eigen::VectorXd key = keys.back();
    const double u = r.uniform();
    if (u < 0.12) {
      key.setZero();
    } else if (u < 0.42) {
      const auto& [tname, angles] = templates()[size_t(r.index(int(templates().size())))];
      (void)tname;
      const bool mirror = r.uniform() < 0.5;
      key.setZero();
      // The arms not named by the template move at random half of the time.
      for (const JointRange& g : jointRanges())
        if (g.sided && (g.name == "shoulder" || g.name == "elbow" || g.name == "wrist" || g.name == "hand") &&
            r.uniform() < 0.5)
          for (const char* side : {".left", ".right"})
            for (size_t i = 0; i < g.dofs.size(); ++i) {
              const int k = L.at(g.name + side) + int(i);
              key[k] = r.uniform(lo[k], hi[k]);
            }
      for (const TemplateAngle& a : angles) {
        std::string k = mirror ? mirrored(a.key) : a.key;
        double deg = a.deg;
        if (mirror && k == a.key && a.dof > 0) deg = -deg;  // unsided left-right angle
        key[L.at(k) + a.dof] = deg * kDeg;
      }
      for (int k = 0; k < D; ++k)  // jitter of 10 % of each range
        key[k] = std::clamp(key[k] + 0.1 * (hi[k] - lo[k]) * r.uniform(-1, 1), lo[k], hi[k]);
    } else {
      // Each group (and side) keeps its value or takes a new one; a new value is
      // uniform in the range, or with probability 0.25 near one of its limits.
      for (const auto& [gkey, offset] : L.offset) {
        if (r.uniform() < 0.4) continue;
        const std::string group = gkey.substr(0, gkey.find('.'));
        const JointRange& g = *std::find_if(jointRanges().begin(), jointRanges().end(),
                                            [&](const JointRange& x) { return x.name == group; });
        const bool toRest = r.uniform() < 0.15;
        for (size_t i = 0; i < g.dofs.size(); ++i) {
          const int k = offset + int(i);
          if (toRest) {
            key[k] = std::clamp(0.0, lo[k], hi[k]);
          } else if (r.uniform() < 0.25) {
            const double edge = r.uniform() < 0.5 ? lo[k] : hi[k];
            key[k] = edge + (edge == lo[k] ? 1 : -1) * 0.1 * (hi[k] - lo[k]) * r.uniform();
          } else {
            key[k] = r.uniform(lo[k], hi[k]);
          }
        }
      }
    }
    keys.push_back(key);
  }
  RowMatrixXd angles(o.frames, D);
  std::vector<double> ys(keys.size());
  for (int k = 0; k < D; ++k) {
    for (size_t i = 0; i < keys.size(); ++i) ys[i] = keys[i][k];
    for (int t = 0; t < o.frames; ++t) angles(t, k) = std::clamp(monotoneCubic(times, ys, t / o.fps), lo[k], hi[k]);
  }
  return poseMotion("coverage", angles, o.fps);
}

Motion sweep(const std::string& name, const CoverageOptions& o) {
  const std::string group = name.substr(6);
  const JointRange& g = *std::find_if(jointRanges().begin(), jointRanges().end(),
                                      [&](const JointRange& x) { return x.name == group; });
  const Layout& L = Layout::get();
  Eigen::VectorXd lo, hi;
  limits(lo, hi);
  // Per degree of freedom: rest -> lower limit (0.8 s), -> upper limit (1.6 s),
  // -> rest (0.8 s), each leg eased (smoothstep). A hinge group (its first angle
  // rests at a limit: the elbow) sweeps its other angles with the hinge held at
  // mid-range (eased in and out with the sweep), where they move the limb.
  const bool hinge = g.dofs.size() > 1 && g.dofs[0].lo == 0;
  const double seg[3] = {0.8 / o.tempo, 1.6 / o.tempo, 0.8 / o.tempo};
  const int perDof = int(std::lround((seg[0] + seg[1] + seg[2]) * o.fps));
  std::vector<int> dofs;
  for (const char* side : g.sided ? std::vector<const char*>{".left", ".right"} : std::vector<const char*>{""})
    for (size_t i = 0; i < g.dofs.size(); ++i) dofs.push_back(L.at(g.name + side) + int(i));
  RowMatrixXd angles = RowMatrixXd::Zero(perDof * int(dofs.size()) + 1, coverageDofCount());
  for (size_t d = 0; d < dofs.size(); ++d) {
    const int k = dofs[d];
    const double path[4] = {0.0, lo[k], hi[k], 0.0};
    for (int f = 0; f < perDof; ++f) {
      double t = f / o.fps;
      int leg = 0;
      while (leg < 2 && t >= seg[leg]) t -= seg[leg++];
      double u = std::clamp(t / seg[leg], 0.0, 1.0);
      u = u * u * (3 - 2 * u);
      angles(int(d) * perDof + f, k) = path[leg] + u * (path[leg + 1] - path[leg]);
      if (hinge && d % g.dofs.size() != 0) {  // the hinge eases in and out with the sweep
        const int flex = dofs[d - d % g.dofs.size()];
        const double w = leg == 0 ? u : leg == 1 ? 1.0 : 1.0 - u;
        angles(int(d) * perDof + f, flex) = w * 0.5 * (lo[flex] + hi[flex]);
      }
    }
  }
  return poseMotion(name, angles, o.fps);
}

}  // namespace

Motion makeCoverageMotion(const std::string& name, const CoverageOptions& o) {
  const std::string where = "built-in motion '" + name + "' options";
  if (!(std::isfinite(o.fps) && o.fps > 0)) throw InputError(where, "fps must be positive");
  if (!(std::isfinite(o.tempo) && o.tempo > 0)) throw InputError(where, "tempo must be positive");
  if (name == "coverage") {
    if (o.frames < 2) throw InputError(where, "frames must be at least 2, got " + std::to_string(o.frames));
    return coverage(o);
  }
  if (name == "identity") {
    if (o.frames < 1) throw InputError(where, "frames must be at least 1, got " + std::to_string(o.frames));
    return poseMotion("identity", RowMatrixXd::Zero(o.frames, coverageDofCount()), o.fps);
  }
  const auto sweeps = sweepNames();
  if (std::find(sweeps.begin(), sweeps.end(), name) != sweeps.end()) return sweep(name, o);
  std::string list = "coverage, identity";
  for (const auto& s : sweeps) list += ", " + s;
  throw InputError("built-in motion '" + name + "'", "unknown (valid: " + list + ")");
}

std::vector<std::string> builtinMotionNames() {
  std::vector<std::string> names = proceduralMotionNames();
  names.push_back("coverage");
  names.push_back("identity");
  for (const auto& s : sweepNames()) names.push_back(s);
  return names;
}

bool isBuiltinMotion(const std::string& name) {
  const auto names = builtinMotionNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

Motion makeBuiltinMotion(const std::string& name, int frames, double fps, uint64_t seed, double variation,
                         int hold_frames) {
  const auto procedural = proceduralMotionNames();
  if (std::find(procedural.begin(), procedural.end(), name) != procedural.end())
    return makeProceduralMotion(name, {frames, fps, seed, variation, hold_frames});
  if (!isBuiltinMotion(name)) {
    std::string list;
    for (const auto& n : builtinMotionNames()) list += (list.empty() ? "" : ", ") + n;
    throw InputError("built-in motion '" + name + "'", "unknown (valid: " + list + ")");
  }
  CoverageOptions co;
  co.frames = frames;
  co.fps = fps;
  co.seed = seed;
  return makeCoverageMotion(name, co);
}

}  // namespace trj
