#include "trj/body/builtin_humanoid.hpp"

#include <cmath>
#include <functional>
#include <iterator>

#include "trj/core/error.hpp"

namespace trj::builtin_detail {
namespace {

// SMPL joint ids (docs/method.md section 7). Lateral joints are named by their left id;
// mirrorJoint() gives the right one.
enum Joint {
  kPelvis = 0, kHip = 1, kSpine1 = 3, kKnee = 4, kSpine2 = 6, kAnkle = 7, kSpine3 = 9,
  kFoot = 10, kNeck = 12, kCollar = 13, kHead = 15, kShoulder = 16, kElbow = 18,
  kWrist = 20, kHand = 22
};
int mirrorJoint(int j, int side) {
  if (side >= 0) return j;
  switch (j) {
    case kHip: case kKnee: case kAnkle: case kFoot: case kCollar: case kShoulder:
    case kElbow: case kWrist: case kHand: return j + 1;
    default: return j;
  }
}

// Torso ring slots, in positive order about +Y (from the left-front corner towards
// the back): outer/inner column, front/back row, side of the body.
constexpr int kSlotOuter[8] = {1, 1, 0, 0, 1, 1, 0, 0};
constexpr int kSlotFront[8] = {1, 0, 0, 0, 0, 1, 1, 1};
constexpr int kSlotSide[8] = {1, 1, 1, -1, -1, -1, -1, 1};
constexpr int kTorsoRings = 6, kLegRings = 10, kFootRings = 3, kArmRings = 10, kHeadRings = 6;

struct Builder {
  HumanoidCage c;
  int addVertex(const CageTag& t) {
    c.tags.push_back(t);
    return int(c.tags.size()) - 1;
  }
  int addQuad(const Quad& q) {
    c.quads.push_back(q);
    return int(c.quads.size()) - 1;
  }
  struct Extrusion {
    std::array<int, 4> ring;   ///< new vertices, one per corner of the extruded face
    std::array<int, 4> sides;  ///< side quad k joins corners k and k+1
  };
  /// Replaces quad `face` by a copy of itself (the new cap) joined to it by four
  /// side quads; orientation is preserved, so the cage stays an oriented manifold.
  Extrusion extrude(int face, const std::function<CageTag(const CageTag&)>& tagOf) {
    Quad q = c.quads[size_t(face)];
    Extrusion e;
    for (int k = 0; k < 4; ++k) e.ring[size_t(k)] = addVertex(tagOf(c.tags[size_t(q[size_t(k)])]));
    for (int k = 0; k < 4; ++k) {
      int k1 = (k + 1) % 4;
      e.sides[size_t(k)] = addQuad({q[size_t(k)], q[size_t(k1)], e.ring[size_t(k1)], e.ring[size_t(k)]});
    }
    c.quads[size_t(face)] = {e.ring[0], e.ring[1], e.ring[2], e.ring[3]};
    return e;
  }
  std::vector<int> loopOf(const Quad& q) const { return {q[0], q[1], q[2], q[3]}; }
  /// Extrudes quad `face` as ring `r` of `part`, its loop stored as `loop`. A new
  /// vertex copies the side and cross-section signs (a, b) of the vertex it comes
  /// from on the limb's previous ring; one that comes from the torso gets them from
  /// `fromTorso(slot, ring, tag)`, given that vertex's torso slot and ring.
  Extrusion extrudeRing(int face, Part part, int r, const std::string& loop,
                        void (*fromTorso)(int slot, int ring, CageTag& n)) {
    Extrusion e = extrude(face, [&](const CageTag& from) {
      CageTag n;
      n.part = part;
      n.ring = r;
      if (from.part == Part::torso) {
        fromTorso(from.slot, from.ring, n);
      } else {
        n.side = from.side;
        n.a = from.a;
        n.b = from.b;
      }
      return n;
    });
    c.loops[loop] = {e.ring.begin(), e.ring.end()};
    return e;
  }
};

HumanoidCage buildCage() {
  Builder B;
  // Torso: six rings of eight vertices, side quads between them, three quads on
  // each end cap (the outer bottom ones become the legs, the middle top one the neck).
  int T[kTorsoRings][8];
  for (int k = 0; k < kTorsoRings; ++k) {
    std::vector<int> loop;
    for (int s = 0; s < 8; ++s) {
      CageTag t;
      t.part = Part::torso;
      t.ring = k;
      t.slot = s;
      t.side = kSlotSide[s];
      T[k][s] = B.addVertex(t);
      loop.push_back(T[k][s]);
    }
    B.c.loops["T" + std::to_string(k)] = loop;
  }
  int armRoot[2] = {-1, -1};
  for (int k = 0; k + 1 < kTorsoRings; ++k)
    for (int i = 0; i < 8; ++i) {
      int i1 = (i + 1) % 8;
      int f = B.addQuad({T[k][i], T[k][i1], T[k + 1][i1], T[k + 1][i]});
      if (k == 4 && i == 0) armRoot[0] = f;  // left side face (+X)
      if (k == 4 && i == 4) armRoot[1] = f;  // right side face (-X)
    }
  const int* b = T[0];
  int legRoot[2] = {B.addQuad({b[0], b[7], b[2], b[1]}), B.addQuad({b[5], b[4], b[3], b[6]})};
  B.addQuad({b[6], b[3], b[2], b[7]});  // crotch
  const int* t = T[kTorsoRings - 1];
  B.addQuad({t[0], t[1], t[2], t[7]});  // left shoulder top
  B.addQuad({t[6], t[3], t[4], t[5]});  // right shoulder top
  int neckRoot = B.addQuad({t[7], t[2], t[3], t[6]});

  const char* sideName[2] = {".l", ".r"};
  for (int s = 0; s < 2; ++s) {
    // Leg: ten rings down to the heel.
    B.c.loops[std::string("legroot") + sideName[s]] = B.loopOf(B.c.quads[size_t(legRoot[s])]);
    Builder::Extrusion e{};
    std::array<int, 4> prev{};
    for (int r = 1; r <= kLegRings; ++r) {
      prev = r == 1 ? std::array<int, 4>{} : e.ring;
      e = B.extrudeRing(legRoot[s], Part::leg, r, "L" + std::to_string(r) + sideName[s],
                        [](int slot, int /*ring*/, CageTag& n) {
                          n.side = kSlotSide[slot];
                          n.a = kSlotOuter[slot] ? 1 : -1;
                          n.b = kSlotFront[slot] ? 1 : -1;
                        });
    }
    // Foot: extruded forward from the front face of the last leg segment.
    int front = -1;
    for (int k = 0; k < 4; ++k) {
      int v0 = prev[size_t(k)], v1 = prev[size_t((k + 1) % 4)];
      if (B.c.tags[size_t(v0)].b > 0 && B.c.tags[size_t(v1)].b > 0) front = e.sides[size_t(k)];
    }
    TRJ_ASSERT(front >= 0, "builtin cage: no front face at the ankle");
    for (int r = 1; r <= kFootRings; ++r) {
      auto f = B.extrude(front, [r](const CageTag& from) {
        CageTag n;
        n.part = Part::foot;
        n.ring = r;
        n.side = from.side;
        n.a = from.a;
        n.b = from.part == Part::leg ? (from.ring == kLegRings - 1 ? 1 : -1) : from.b;
        return n;
      });
      B.c.loops["F" + std::to_string(r) + sideName[s]] = {f.ring[0], f.ring[1], f.ring[2], f.ring[3]};
    }
    // Arm: ten rings from the shoulder to the finger tips.
    B.c.loops[std::string("armroot") + sideName[s]] = B.loopOf(B.c.quads[size_t(armRoot[s])]);
    for (int r = 1; r <= kArmRings; ++r) {
      B.extrudeRing(armRoot[s], Part::arm, r, "A" + std::to_string(r) + sideName[s],
                    [](int slot, int ring, CageTag& n) {
                      n.side = kSlotSide[slot];
                      n.a = kSlotFront[slot] ? 1 : -1;
                      n.b = ring == kTorsoRings - 1 ? 1 : -1;
                    });
    }
  }
  // Neck and head.
  B.c.loops["neckroot"] = B.loopOf(B.c.quads[size_t(neckRoot)]);
  for (int r = 1; r <= kHeadRings; ++r) {
    // The head is on the midline: side 0 on every ring.
    B.extrudeRing(neckRoot, Part::head, r, r <= 2 ? "N" + std::to_string(r) : "H" + std::to_string(r - 2),
                  [](int slot, int /*ring*/, CageTag& n) {
                    n.side = 0;
                    n.a = kSlotSide[slot];
                    n.b = kSlotFront[slot] ? 1 : -1;
                  });
  }
  return B.c;
}

// ---- the design -------------------------------------------------------------
// All lengths in metres for the mean body (p = 0), left side (+X); the right side
// is the mirror image. Each shape parameter p_i scales or offsets some of them so
// that p_i = +-1 is a plausible one-standard-deviation change.

/// Corner offset of a 4-vertex ring whose limit cross-section should have
/// radius r: the interpolating Catmull-Clark curve through four points at
/// (+-d, +-d) is close to a circle of radius 1.4 d.
constexpr double kCorner = 0.714;

struct Spec {
  // multipliers / offsets from the shape parameters
  double height, girth, leg, torso, arm, shoulder, hipw, belly, chest, butt, head, neck,
      thigh, armg, foot, hand;
  // derived layout
  double yAnkle, yKnee, yHip, yPelvis, yNeckBase, yN2;
  double legX;       ///< multiplier of the legs' x positions
  double shoulderX;  ///< multiplier of the shoulders' x positions
  Eigen::Vector3d hip, knee, ankle, shoulderJ, elbow, wrist;
};

/// What each shape parameter p_i changes, in the order of p: the field of Spec it
/// sets to base + gain * p_i (scale factors have base 1; belly, chest and butt are
/// offsets in metres with base 0).
struct ShapeGain {
  double Spec::*field;
  double base, gain;
};
constexpr ShapeGain kShapeGains[] = {
    {&Spec::height, 1, 0.040},   {&Spec::girth, 1, 0.070},    {&Spec::leg, 1, 0.035},      {&Spec::torso, 1, 0.040},
    {&Spec::arm, 1, 0.040},      {&Spec::shoulder, 1, 0.060}, {&Spec::hipw, 1, 0.060},     {&Spec::belly, 0, 0.020},
    {&Spec::chest, 0, 0.016},    {&Spec::butt, 0, 0.016},     {&Spec::head, 1, 0.050},     {&Spec::neck, 1, 0.100},
    {&Spec::thigh, 1, 0.080},    {&Spec::armg, 1, 0.080},     {&Spec::foot, 1, 0.050},     {&Spec::hand, 1, 0.060}};
static_assert(std::size(kShapeGains) == kShapeParams, "one gain per shape parameter");

Spec makeSpec(const Eigen::VectorXd& p) {
  TRJ_ASSERT(p.size() == kShapeParams, "builtin body: wrong number of shape parameters");
  Spec s;
  for (int i = 0; i < kShapeParams; ++i) s.*kShapeGains[i].field = kShapeGains[i].base + kShapeGains[i].gain * p[i];

  s.yAnkle = 0.080 * s.leg;
  s.yKnee = s.yAnkle + 0.390 * s.leg;
  s.yHip = s.yKnee + 0.380 * s.leg;
  s.yPelvis = s.yHip + 0.080 * s.torso;
  s.yNeckBase = s.yPelvis + 0.510 * s.torso;
  s.yN2 = s.yNeckBase + 0.032 + 0.033 * s.neck;
  s.legX = (1 + 0.6 * (s.hipw - 1)) * (1 + 0.8 * (s.girth - 1));
  s.shoulderX = s.shoulder * s.girth;
  s.hip = {0.085 * s.legX, s.yHip, 0.0};
  s.knee = {0.095 * s.legX, s.yKnee, 0.005};
  s.ankle = {0.095 * s.legX, s.yAnkle, -0.030};
  s.shoulderJ = {0.170 * s.shoulderX, s.yPelvis + 0.460 * s.torso, -0.015};
  s.elbow = s.shoulderJ + s.arm * Eigen::Vector3d(0.260, -0.003, -0.005);
  s.wrist = s.shoulderJ + s.arm * Eigen::Vector3d(0.505, -0.003, -0.005);
  return s;
}

/// Rings 2-5: heights tau above the pelvis joint, scaled by the torso length. Rings
/// 0-1 belong to the hips (see torsoTarget). The outer columns of rings 4-5 (the
/// arm roots) follow the shoulder joint; their values here are the mean body's.
struct TorsoRing {
  double tauOF, tauOB, tauIF, tauIB;  ///< heights of outer-front, outer-back, inner-front, inner-back
  double a, b;                        ///< x of the outer and inner columns
  double zOF, zOB, zIF, zIB;          ///< z of outer-front, outer-back, inner-front, inner-back
};
constexpr TorsoRing kTorso[kTorsoRings] = {
    {-0.110, -0.130, -0.150, -0.160, 0.155, 0.030, 0.065, -0.085, 0.070, -0.095},  // crotch
    {-0.020, -0.020, -0.020, -0.020, 0.158, 0.075, 0.080, -0.090, 0.100, -0.115},  // hips
    {0.100, 0.100, 0.100, 0.100, 0.135, 0.070, 0.075, -0.075, 0.105, -0.085},      // waist
    {0.220, 0.220, 0.220, 0.220, 0.140, 0.070, 0.080, -0.080, 0.100, -0.090},      // lower chest
    {0.350, 0.350, 0.350, 0.350, 0.150, 0.070, 0.085, -0.085, 0.115, -0.095},      // armpits
    {0.480, 0.480, 0.510, 0.510, 0.175, 0.055, 0.035, -0.060, 0.045, -0.050},      // shoulders
};
constexpr double kTorsoZc = -0.005;  ///< the torso's centre line (girth scales about it)

/// A 4-vertex ring: centre, the two cross axes and the radii on each side of them.
Eigen::Vector3d ringCorner(const Eigen::Vector3d& c, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                           double uPos, double uNeg, double vPos, double vNeg, int a, int b) {
  return c + kCorner * ((a > 0 ? uPos : -uNeg) * u + (b > 0 ? vPos : -vNeg) * v);
}

struct LimbRing {
  double t;                        ///< position along the segment (see use)
  double rOut, rIn, rFront, rBack;
  double dz;
};
// Legs: rings 1-3 along hip->knee, 4-9 along knee->ankle (t in [0, 1]).
constexpr LimbRing kLeg[kLegRings - 1] = {
    {0.30, 0.083, 0.064, 0.078, 0.088, -0.005}, {0.56, 0.077, 0.062, 0.074, 0.076, 0.0},
    {0.82, 0.064, 0.056, 0.064, 0.058, 0.0},    {0.00, 0.052, 0.050, 0.054, 0.050, 0.0},
    {0.14, 0.050, 0.051, 0.050, 0.058, -0.005}, {0.35, 0.050, 0.050, 0.044, 0.066, -0.005},
    {0.60, 0.043, 0.043, 0.038, 0.050, 0.0},    {0.85, 0.034, 0.034, 0.033, 0.036, 0.0},
    {1.00, 0.033, 0.032, 0.036, 0.034, 0.0},
};

/// Centre and radii (outer, inner, front, back) of leg ring 1..9.
struct LegRingShape {
  Eigen::Vector3d c;
  double rOut, rIn, rFront, rBack;
};
LegRingShape legRing(const Spec& s, int ring) {
  const LimbRing& R = kLeg[ring - 1];
  LegRingShape L;
  double thigh;
  if (ring <= 3) {
    // Ring 1, just below the crotch, keeps its distance to the hip joint, so the
    // crotch never folds whatever the leg length.
    L.c = s.hip + (ring == 1 ? R.t / s.leg : R.t) * (s.knee - s.hip);
    // Thighs widen with the hips.
    thigh = s.thigh * (1 + 0.5 * (s.hipw - 1));
  } else {
    L.c = s.knee + R.t * (s.ankle - s.knee);
    thigh = ring == 4 ? 1 + 0.5 * (s.thigh - 1) : 1.0;
  }
  L.c.z() += R.dz;
  // Legs grow outwards more than inwards (towards the other leg).
  const double k = s.girth * thigh, kIn = s.girth * (1 + 0.25 * (thigh - 1));
  L.rOut = R.rOut * k;
  L.rIn = R.rIn * kIn;
  L.rFront = R.rFront * k;
  // The back of the upper thigh follows the buttocks (the crotch ring's back moves
  // by 0.7 s.butt) and grows less with the thigh girth.
  const double kBack = s.girth * (1 + 0.5 * (thigh - 1));
  L.rBack = R.rBack * kBack + (ring == 1 ? 0.7 * s.butt / kCorner : 0.0);
  return L;
}

Eigen::Vector3d legTarget(const Spec& s, const CageTag& t) {
  const Eigen::Vector3d X(1, 0, 0), Z(0, 0, 1);
  if (t.ring == kLegRings) {  // heel
    Eigen::Vector3d c(s.ankle.x(), 0.025, s.ankle.z() - 0.010 * s.foot);
    double gf = 1 + 0.3 * (s.girth - 1);
    return ringCorner(c, X, Z, 0.033 * gf, 0.031 * gf, 0.045 * s.foot, 0.050 * s.foot, t.a, t.b);
  }
  const LegRingShape L = legRing(s, t.ring);
  return ringCorner(L.c, X, Z, L.rOut, L.rIn, L.rFront, L.rBack, t.a, t.b);
}

Eigen::Vector3d torsoTarget(const Spec& s, int ring, int slot) {
  const TorsoRing& R = kTorso[ring];
  const bool outer = kSlotOuter[slot], front = kSlotFront[slot];
  double tau = outer ? (front ? R.tauOF : R.tauOB) : (front ? R.tauIF : R.tauIB);
  double x = outer ? R.a : R.b;
  double z = outer ? (front ? R.zOF : R.zOB) : (front ? R.zIF : R.zIB);
  // Widths: hips at the bottom, shoulders at the top.
  const double hipw[kTorsoRings] = {1, 1, 0.4, 0, 0, 0};
  x *= 1 + hipw[ring] * (s.hipw - 1);
  if (outer) {
    const double sh[kTorsoRings] = {0, 0, 0, 0.2, 0.5, 1};
    x *= 1 + sh[ring] * (s.shoulder - 1);
  }
  // Soft-tissue shape offsets (metres), inner columns more than outer ones.
  const double inOut = outer ? 0.5 : 1.0;
  if (front) {
    const double belly[kTorsoRings] = {0, 0.4, 1.0, 0.5, 0, 0};
    const double chest[kTorsoRings] = {0, 0, 0, 0.3, 1.0, 0};
    z += inOut * (belly[ring] * s.belly + chest[ring] * s.chest);
  } else {
    const double butt[kTorsoRings] = {0.7, 1.0, 0.2, 0, 0, 0};
    z -= inOut * butt[ring] * s.butt;
  }
  x *= s.girth;
  z = kTorsoZc + (z - kTorsoZc) * s.girth;
  // The two bottom rings belong to the hips: their height follows the hip joint,
  // not the torso length.
  double y = ring <= 1 ? s.yHip + (tau + 0.080) * (1 + (ring == 1 ? 0.5 : 0.0) * (s.torso - 1))
                       : s.yPelvis + tau * s.torso;
  if (outer && ring >= 4) {
    // The arm roots move with the shoulder joints and scale with the girth, like
    // the first arm ring, so the shoulders never fold.
    x = s.shoulderJ.x() + (ring == 4 ? -0.020 : 0.005) * s.girth;
    y = s.shoulderJ.y() + (ring == 4 ? -0.110 : 0.020) * s.girth;
  }
  if (ring == 0 && !outer) {
    // The crotch stays just inside the thighs' inner sides, whatever the shape.
    const LegRingShape L = legRing(s, 1);
    x = L.c.x() - kCorner * L.rIn - 0.007 * s.girth;
  }
  return {x, y, z};
}

struct FootRing {
  double dz, dx, wOut, wIn, yc, hh;
};
constexpr FootRing kFootR[kFootRings] = {
    {0.060, 0.006, 0.043, 0.038, 0.040, 0.033},
    {0.130, 0.012, 0.047, 0.043, 0.028, 0.025},
    {0.185, 0.015, 0.040, 0.043, 0.020, 0.017},
};

Eigen::Vector3d footTarget(const Spec& s, const CageTag& t) {
  const FootRing& R = kFootR[t.ring - 1];
  double gf = 1 + 0.3 * (s.girth - 1);
  Eigen::Vector3d c(s.ankle.x() + R.dx * s.legX, R.yc, s.ankle.z() + R.dz * s.foot);
  return ringCorner(c, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), R.wOut * gf, R.wIn * gf,
                    R.hh, R.hh, t.a, t.b);
}

struct ArmRing {
  double d;  ///< distance from the shoulder (rings 1-7, scaled by arm) or wrist (8-10)
  double rTop, rBottom, rFront, rBack, dy, dz;
};
constexpr ArmRing kArm[kArmRings] = {
    {0.045, 0.058, 0.054, 0.055, 0.057, -0.005, 0.0},
    {0.100, 0.049, 0.048, 0.047, 0.049, -0.005, 0.0},
    {0.180, 0.044, 0.044, 0.042, 0.044, -0.003, 0.0},
    {0.260, 0.037, 0.037, 0.036, 0.038, -0.003, -0.005},  // elbow
    {0.330, 0.040, 0.039, 0.041, 0.040, -0.003, -0.005},
    {0.420, 0.032, 0.031, 0.034, 0.033, -0.003, -0.005},
    {0.505, 0.021, 0.021, 0.029, 0.029, -0.003, -0.005},  // wrist
    {0.045, 0.020, 0.018, 0.046, 0.043, 0.0, 0.0},        // palm (from the wrist, scaled by hand)
    {0.095, 0.016, 0.014, 0.047, 0.042, 0.0, 0.0},        // knuckles
    {0.150, 0.012, 0.011, 0.042, 0.038, 0.0, 0.0},        // fingers
};

Eigen::Vector3d armTarget(const Spec& s, const CageTag& t) {
  const ArmRing& R = kArm[t.ring - 1];
  const Eigen::Vector3d Y(0, 1, 0), Z(0, 0, 1);
  Eigen::Vector3d c;
  double k;
  if (t.ring <= 7) {
    c = s.shoulderJ + Eigen::Vector3d(R.d * s.arm, R.dy, R.dz);
    const double girthShare[7] = {1, 1, 1, 1, 1, 1, 0.6};
    const double armgShare[7] = {0, 1, 1, 0.7, 1, 0.8, 0.3};
    k = (1 + girthShare[t.ring - 1] * (s.girth - 1)) * (1 + armgShare[t.ring - 1] * (s.armg - 1));
  } else {
    c = s.wrist + Eigen::Vector3d(R.d * s.hand, R.dy, R.dz);
    k = s.hand * (1 + 0.2 * (s.girth - 1));
  }
  return ringCorner(c, Z, Y, R.rFront * k, R.rBack * k, R.rTop * k, R.rBottom * k, t.a, t.b);
}

struct HeadRing {
  double dy, zc, rx, rFront, rBack;
};
constexpr HeadRing kHeadR[kHeadRings] = {
    {0.032, -0.010, 0.055, 0.055, 0.057},  // neck (above the neck base)
    {0.065, -0.008, 0.056, 0.058, 0.060},  // under the chin (at yN2)
    {0.035, 0.018, 0.068, 0.092, 0.085},   // jaw (above ring N2, scaled by head)
    {0.100, 0.015, 0.080, 0.100, 0.102},   // cheekbones and ears
    {0.160, 0.010, 0.070, 0.088, 0.092},   // forehead
    {0.195, 0.005, 0.040, 0.052, 0.055},   // crown
};

Eigen::Vector3d headTarget(const Spec& s, const CageTag& t) {
  const HeadRing& R = kHeadR[t.ring - 1];
  // Rings N1-N2 (the neck) scale with the girth, the head's rings with the head.
  // Ring N1 keeps its distance to the neck base; the neck length acts above it.
  const double y = t.ring == 1 ? s.yNeckBase + R.dy : t.ring == 2 ? s.yN2 : s.yN2 + R.dy * s.head;
  const double k = t.ring <= 2 ? s.girth : s.head;
  return ringCorner(Eigen::Vector3d(0, y, R.zc), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(), R.rx * k,
                    R.rx * k, R.rFront * k, R.rBack * k, t.a, t.b);
}

}  // namespace

const HumanoidCage& humanoidCage() {
  static const HumanoidCage cage = buildCage();
  return cage;
}

Vertices cageTargets(const HumanoidCage& cage, const Eigen::VectorXd& p, const Frame& frame) {
  const Spec s = makeSpec(p);
  Vertices T(cage.numVertices(), 3);
  for (int v = 0; v < cage.numVertices(); ++v) {
    const CageTag& t = cage.tags[size_t(v)];
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    switch (t.part) {
      case Part::torso: {
        // Evaluate as the left-side slot and mirror.
        int slot = t.slot;
        if (kSlotSide[slot] < 0) {
          static const int mirror[8] = {-1, -1, -1, 2, 1, 0, 7, -1};
          slot = mirror[slot];
        }
        x = torsoTarget(s, t.ring, slot);
        break;
      }
      case Part::leg: x = legTarget(s, t); break;
      case Part::foot: x = footTarget(s, t); break;
      case Part::arm: x = armTarget(s, t); break;
      case Part::head: x = headTarget(s, t); break;
    }
    if (t.side < 0) x.x() = -x.x();
    x.y() += frame.floorShift;
    T.row(v) = (frame.scale * s.height) * x.transpose();
  }
  return T;
}

RowMatrix designJoints(const Eigen::VectorXd& p, const Frame& frame) {
  const Spec s = makeSpec(p);
  RowMatrix J = RowMatrix::Zero(kJoints, 3);
  auto setBoth = [&](int left, const Eigen::Vector3d& x) {
    J.row(left) = x.transpose();
    J.row(left + 1) = Eigen::Vector3d(-x.x(), x.y(), x.z()).transpose();
  };
  J.row(kPelvis) << 0, s.yPelvis, 0;
  J.row(kSpine1) << 0, s.yPelvis + 0.120 * s.torso, -0.015;
  J.row(kSpine2) << 0, s.yPelvis + 0.250 * s.torso, -0.010;
  J.row(kSpine3) << 0, s.yPelvis + 0.310 * s.torso, -0.005;
  J.row(kNeck) << 0, s.yNeckBase + 0.015 * s.neck, -0.010;
  J.row(kHead) << 0, s.yN2 + 0.015, 0.0;
  setBoth(kHip, s.hip);
  setBoth(kKnee, s.knee);
  setBoth(kAnkle, s.ankle);
  setBoth(kFoot, Eigen::Vector3d(s.ankle.x() + 0.012 * s.legX, 0.025, s.ankle.z() + 0.130 * s.foot));
  setBoth(kCollar, Eigen::Vector3d(0.075 * s.shoulderX, s.yPelvis + 0.440 * s.torso, -0.015));
  setBoth(kShoulder, s.shoulderJ);
  setBoth(kElbow, s.elbow);
  setBoth(kWrist, s.wrist);
  setBoth(kHand, s.wrist + Eigen::Vector3d(0.085 * s.hand, 0.0, 0.0));
  J.col(1).array() += frame.floorShift;
  return (frame.scale * s.height) * J;
}

RowMatrix cageWeights(const HumanoidCage& cage) {
  using W = std::vector<std::pair<int, double>>;
  // The joints each limb ring moves with, rings 1 to 10 from the body outwards.
  static_assert(kLegRings == 10 && kArmRings == 10, "the tables below list 10 rings a limb");
  const W legRings[kLegRings] = {
      {{kHip, 0.9}, {kPelvis, 0.1}}, {{kHip, 1}}, {{kHip, 1}}, {{kHip, 0.5}, {kKnee, 0.5}}, {{kKnee, 1}},
      {{kKnee, 1}}, {{kKnee, 1}}, {{kKnee, 1}}, {{kKnee, 0.5}, {kAnkle, 0.5}}, {{kAnkle, 1}}};
  const W armRings[kArmRings] = {
      {{kCollar, 0.3}, {kShoulder, 0.7}}, {{kShoulder, 1}}, {{kShoulder, 1}}, {{kShoulder, 0.5}, {kElbow, 0.5}},
      {{kElbow, 1}}, {{kElbow, 1}}, {{kElbow, 0.5}, {kWrist, 0.5}}, {{kWrist, 1}}, {{kWrist, 0.5}, {kHand, 0.5}},
      {{kHand, 1}}};
  RowMatrix M = RowMatrix::Zero(cage.numVertices(), kJoints);
  for (int v = 0; v < cage.numVertices(); ++v) {
    const CageTag& t = cage.tags[size_t(v)];
    W w;
    int side = t.side;
    switch (t.part) {
      case Part::torso: {
        bool outer = kSlotOuter[t.slot];
        side = kSlotSide[t.slot];
        switch (t.ring) {
          case 0: w = {{kPelvis, outer ? 0.45 : 0.5}, {kHip, outer ? 0.55 : 0.5}}; break;
          case 1: w = {{kPelvis, 0.9}, {kHip, 0.1}}; break;
          case 2: w = {{kPelvis, 0.45}, {kSpine1, 0.55}}; break;
          case 3: w = {{kSpine1, 0.45}, {kSpine2, 0.55}}; break;
          case 4:
            w = outer ? W{{kSpine3, 0.6}, {kCollar, 0.25}, {kShoulder, 0.15}}
                      : W{{kSpine2, 0.3}, {kSpine3, 0.7}};
            break;
          default:
            w = outer ? W{{kCollar, 0.6}, {kShoulder, 0.4}}
                      : W{{kSpine3, 0.5}, {kNeck, 0.3}, {kCollar, 0.2}};
        }
        break;
      }
      case Part::leg:
      case Part::arm:
        TRJ_ASSERT(t.ring >= 1 && t.ring <= kLegRings, "limb rings are 1 to 10");
        w = (t.part == Part::leg ? legRings : armRings)[t.ring - 1];
        break;
      case Part::foot:
        w = t.ring == 1 ? W{{kAnkle, 1}} : t.ring == 2 ? W{{kAnkle, 0.5}, {kFoot, 0.5}} : W{{kFoot, 1}};
        break;
      case Part::head:
        w = t.ring == 1 ? W{{kNeck, 1}} : t.ring == 2 ? W{{kNeck, 0.4}, {kHead, 0.6}} : W{{kHead, 1}};
        break;
    }
    double sum = 0;
    for (auto [j, x] : w) {
      M(v, mirrorJoint(j, side)) += x;
      sum += x;
    }
    TRJ_ASSERT(std::abs(sum - 1) < 1e-12, "builtin cage weights must sum to 1");
  }
  return M;
}

Eigen::VectorXd cageSoftness(const HumanoidCage& cage) {
  Eigen::VectorXd s(cage.numVertices());
  for (int v = 0; v < cage.numVertices(); ++v) {
    const CageTag& t = cage.tags[size_t(v)];
    double x = 0;
    switch (t.part) {
      case Part::torso: {
        bool outer = kSlotOuter[t.slot], front = kSlotFront[t.slot];
        // {inner front, outer front, outer back, inner back}
        const double table[kTorsoRings][4] = {
            {0.3, 0.5, 0.7, 0.9}, {0.7, 0.6, 0.6, 0.8}, {1.0, 0.7, 0.4, 0.3},
            {0.7, 0.5, 0.3, 0.2}, {0.6, 0.3, 0.2, 0.15}, {0.1, 0.1, 0.1, 0.05}};
        int col = front ? (outer ? 1 : 0) : (outer ? 2 : 3);
        x = table[t.ring][col];
        break;
      }
      case Part::leg: {
        const double front[kLegRings] = {0.7, 0.6, 0.4, 0.05, 0.05, 0.05, 0.05, 0.0, 0.0, 0.0};
        const double back[kLegRings] = {0.85, 0.6, 0.4, 0.1, 0.3, 0.45, 0.25, 0.05, 0.0, 0.0};
        x = t.b > 0 ? front[t.ring - 1] : back[t.ring - 1];
        break;
      }
      case Part::foot: x = 0; break;
      case Part::arm: {
        const double top[kArmRings] = {0.15, 0.35, 0.3, 0.05, 0.15, 0.1, 0, 0, 0, 0};
        const double bottom[kArmRings] = {0.2, 0.7, 0.6, 0.05, 0.2, 0.1, 0, 0, 0, 0};
        x = t.b > 0 ? top[t.ring - 1] : bottom[t.ring - 1];
        break;
      }
      case Part::head: x = t.ring == 1 ? 0.05 : 0.0; break;
    }
    s[v] = x;
  }
  return s;
}

const std::vector<std::vector<std::string>>& jointLoops() {
  static const std::vector<std::vector<std::string>> loops = [] {
    std::vector<std::vector<std::string>> l(kJoints);
    l[kPelvis] = {"T1", "T2"};
    l[kSpine1] = {"T2", "T3"};
    l[kSpine2] = {"T3", "T4"};
    l[kSpine3] = {"T3", "T4"};
    l[kNeck] = {"neckroot", "N1"};
    l[kHead] = {"N2", "H1"};
    for (int s = 0; s < 2; ++s) {
      std::string x = s == 0 ? ".l" : ".r";
      l[kHip + s] = {"legroot" + x, "T1"};
      l[kKnee + s] = {"L3" + x, "L4" + x, "L5" + x};
      l[kAnkle + s] = {"L8" + x, "L9" + x, "L10" + x};
      l[kFoot + s] = {"F1" + x, "F2" + x, "F3" + x};
      l[kCollar + s] = {"T4", "T5"};
      l[kShoulder + s] = {"armroot" + x, "A1" + x, "T5"};
      l[kElbow + s] = {"A3" + x, "A4" + x, "A5" + x};
      l[kWrist + s] = {"A6" + x, "A7" + x, "A8" + x};
      l[kHand + s] = {"A8" + x, "A9" + x, "A10" + x};
    }
    return l;
  }();
  return loops;
}

}  // namespace trj::builtin_detail
