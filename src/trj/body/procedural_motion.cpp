#include "trj/body/procedural_motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "trj/body/anatomy.hpp"
#include "trj/body/rotation.hpp"
#include "trj/body/skeleton.hpp"
#include "trj/core/error.hpp"
#include "trj/core/random.hpp"

namespace trj {

namespace {

using namespace anatomy;

constexpr double kPi = M_PI;
constexpr double kGravity = 9.81;  // m/s^2, for flight heights H = g T^2 / 8

double rc(double x) { return 0.5 * (1 + std::cos(x)); }  // raised cosine in [0, 1]
double frac(double x) { return x - std::floor(x); }
double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * (3 - 2 * u);
}
/// Periodic raised-cosine window on the unit cycle: 1 at `c`, 0 beyond half-width w.
double window(double tau, double c, double w) {
  double d = frac(tau - c + 0.5) - 0.5;
  if (std::abs(d) >= w) return 0;
  double k = std::cos(0.5 * kPi * d / w);
  return k * k;
}
/// Asymmetric version: half-width wl before `c`, wr after it.
double window2(double tau, double c, double wl, double wr) {
  double d = frac(tau - c + 0.5) - 0.5;
  double w = d < 0 ? wl : wr;
  if (std::abs(d) >= w) return 0;
  double k = std::cos(0.5 * kPi * d / w);
  return k * k;
}
/// Flight height profile over [t0, t1] of the unit cycle, 0..1, 0 elsewhere: a
/// ballistic arc's height with the take-off and landing rounded (sin^2), so the
/// root's velocity stays continuous.
double flightArc(double tau, double t0, double t1) {
  if (tau <= t0 || tau >= t1) return 0;
  double k = std::sin(kPi * (tau - t0) / (t1 - t0));
  return k * k;
}

/// Smooth lower bound of the minimum: -tau log sum exp(-x / tau).
double softMin(const Eigen::Ref<const Eigen::VectorXd>& x, double tau) {
  const double lo = x.minCoeff();
  double sum = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) sum += std::exp(-(x[i] - lo) / tau);
  return lo - tau * std::log(sum);
}

/// One subject's style. Every value is mean + variation * spread.
struct Style {
  double speed, amp, arm, knee, lean, elbow, asym, phase, arm_down, bounce, travel;
  double w[6];       // motion-specific weights in [0, 1]
  double sg;         // preferred side (+1 left, -1 right)
  int pattern[4];    // punch sequence (0 left, 1 right)
  double height = 0; // pelvis offset of the gaits (set by their prepare step)
};

uint64_t hashName(const std::string& s) {
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

Style drawStyle(uint64_t seed, const std::string& name, double var) {
  Rng r(seed * 0x9E3779B97F4A7C15ULL ^ hashName(name));
  auto around = [&](double mean, double spread) { return mean + var * r.uniform(-spread, spread); };
  Style s;
  s.speed = around(1.0, 0.15);
  s.amp = around(1.0, 0.2);
  s.arm = around(1.0, 0.35);
  s.knee = around(1.0, 0.15);
  s.lean = around(0.04, 0.04);
  s.elbow = around(0.3, 0.15);
  s.asym = around(0.0, 0.08);
  s.phase = var > 0 ? r.uniform(0, 2 * kPi) : 0.0;
  s.arm_down = around(1.28, 0.1);
  s.bounce = around(1.0, 0.2);
  s.travel = around(0.5, 0.5);  // 0..1, scales the forward drift of jumps and hops
  for (double& w : s.w) w = var > 0 ? std::clamp(0.5 + var * r.uniform(-0.5, 0.5), 0.0, 1.0) : 0.5;
  s.sg = (var > 0 && r.uniform(0, 1) < 0.5) ? -1.0 : 1.0;
  for (int& p : s.pattern) p = (var > 0 && r.uniform(0, 1) < 0.5) ? 1 : 0;
  s.pattern[0] = 0;
  s.pattern[1] = 1;  // every subject throws both hands
  return s;
}

/// The pose of one instant: local rotations, the root's horizontal position (x, z)
/// and either its height above the ground (`lift`, the soles then decide the rest)
/// or, for motions that plan their feet, trans.y itself (`height`).
struct PoseFrame {
  std::array<Eigen::Matrix3d, kJoints> R;
  double lift = 0;
  bool has_height = false;  // trans.y is `height` (gaits) instead of soles on the ground + lift
  double height = 0;
  Eigen::Vector2d horiz = Eigen::Vector2d::Zero();
  PoseFrame() { R.fill(Eigen::Matrix3d::Identity()); }
};

// ---- the motions (t in seconds) -----------------------------------------------

// ---- walking and running: footprints on the ground and leg inverse kinematics ----
//
// The feet follow planned paths: planted on footprints during stance (rolling
// over the heel at strike and over the ball at push-off, toes kept level), a
// smooth arc between footprints in swing. The pelvis moves forward at constant
// speed with a periodic bob; each leg's hip and knee come from two-link inverse
// kinematics in the sagittal plane (knee in front), so the stance foot does not
// slide and the knee only flexes.

struct GaitParams {
  double f;          // gait cycles per second
  double beta;       // stance fraction of the cycle
  double step;       // step length, metres (stride = 2 step)
  double under;      // stance fraction at which the ankle passes under the hip
  double bob;        // pelvis bob amplitude, metres
  double bob_phase;  // left-leg cycle fraction of the highest pelvis
  double lift;       // swing height of the ankle, metres
  double lift_peak;  // fraction of the swing where the ankle is highest
  double heel_rise;  // half-width (cycle fraction) of the heel rise before toe-off
  double push;       // foot pitch at toe-off (toes down), radians
  double strike;     // foot pitch at heel strike (toes up), radians
  double base_pitch; // foot pitch added over the whole cycle (> 0: on the forefoot)
  double swing_ankle;  // ankle flexion (toes down > 0) in mid-swing, relative to the shin
  double tilt;       // forward tilt of the pelvis
  double yaw, roll;  // pelvis rotation amplitudes
  double arm_fwd, arm_swing, elbow, elbow_swing, lean;
};

/// A walk's or a run's parameters for one style, the two side by side (walk : run).
GaitParams gaitParams(bool running, const Style& s) {
  const auto pick = [running](double walk, double run) { return running ? run : walk; };
  GaitParams g;
  g.f = pick(0.9, 1.5) * s.speed;
  g.beta = pick(0.6, 0.38);
  g.step = pick(0.55, 0.8) * s.amp;
  g.under = pick(0.42, 0.45);  // walk: heel rise lets the back foot trail further than the front one leads
  g.bob = pick(0.018, 0.035) * s.bounce;
  g.bob_phase = pick(0.3, 0.44);  // mid-stance : mid-flight
  g.lift = running ? 0.25 * s.knee : 0.09;
  g.lift_peak = 0.4;
  g.heel_rise = pick(0.2, 0.15);
  g.push = pick(0.55, 0.7);
  g.strike = pick(0.25, 0.0);
  g.base_pitch = pick(0.0, 0.2);  // run: mid- and forefoot running
  g.swing_ankle = pick(0.0, 0.25);
  g.tilt = pick(0.05, 0.12);
  g.yaw = pick(0.07, 0.12) * s.amp;
  g.roll = pick(0.03, 0.04);
  g.arm_fwd = pick(0.05, 0.15);
  g.arm_swing = pick(0.32, 0.55) * s.arm;
  g.elbow = running ? 1.3 + 0.3 * s.elbow : s.elbow;
  g.elbow_swing = running ? 0.3 : 0.25 * s.arm;
  g.lean = running ? 0.08 + s.lean : s.lean;
  return g;
}

/// Rest geometry of one leg in the sagittal (y, z) plane.
struct LegGeometry {
  int hip, knee, ankle;
  double L1, L2, theta1, theta2, reach;  // thigh, shin, their rest angles, hip-ankle distance
  Eigen::Vector2d heel, ball;            // roll pivots relative to the ankle: heel point, toe joint
};

/// Angle of a (y, z) vector from straight down towards +Z; Rx(a) maps angle th to th - a.
double sagittalAngle(const Eigen::Vector2d& v) { return std::atan2(v.y(), -v.x()); }
Eigen::Vector2d yz(const Eigen::RowVector3d& p) { return {p.y(), p.z()}; }
Eigen::Vector2d rotYZ(double a, const Eigen::Vector2d& v) {  // Rx(a) on (y, z)
  return {v.x() * std::cos(a) - v.y() * std::sin(a), v.x() * std::sin(a) + v.y() * std::cos(a)};
}

const LegGeometry& legGeometry(bool left) {
  static const std::array<LegGeometry, 2> legs = [] {
    std::array<LegGeometry, 2> out;
    const ProceduralReferenceBody& b = proceduralReferenceBody();
    for (int side = 0; side < 2; ++side) {
      LegGeometry& g = out[size_t(side)];
      g.hip = side == 0 ? l_hip : r_hip;
      g.knee = side == 0 ? l_knee : r_knee;
      g.ankle = side == 0 ? l_ankle : r_ankle;
      const Eigen::Vector2d h = yz(b.joints.row(g.hip)), k = yz(b.joints.row(g.knee)), a = yz(b.joints.row(g.ankle));
      g.L1 = (k - h).norm();
      g.L2 = (a - k).norm();
      g.theta1 = sagittalAngle(k - h);
      g.theta2 = sagittalAngle(a - k);
      g.reach = (a - h).norm();
      g.heel = yz(b.sole_points.row(3 * side + 0)) - a;
      g.ball = yz(b.joints.row(side == 0 ? l_foot : r_foot)) - a;  // the toes' joint
    }
    return out;
  }();
  return legs[left ? 0 : 1];
}

/// Foot pitch over the cycle (0 = heel strike): toes up at strike, flat, heel rise
/// to `push` at toe-off (beta), back to level in swing. The push-off part separately
/// (the toes are kept level against it).
double pushPitch(const GaitParams& g, double c) {
  return g.push * window2(c, g.beta, g.heel_rise, 0.6 * (1 - g.beta));
}
/// The part of the pitch the toes are kept level against (the foot is on its ball).
double toePitch(const GaitParams& g, double c) { return g.base_pitch + pushPitch(g, c); }
double footPitch(const GaitParams& g, double c) {
  return g.base_pitch + pushPitch(g, c) - g.strike * window2(c, 0.0, 0.35 * (1 - g.beta), 0.1);
}

/// Ankle position (y, z) of a foot planted at footprint z = `print` and pitched by
/// `pitch`, rolling over its heel (pitch < 0) or ball (pitch > 0).
Eigen::Vector2d plantedAnkle(const LegGeometry& leg, double ankleRestY, double print, double pitch) {
  const Eigen::Vector2d flat(ankleRestY, print);
  const Eigen::Vector2d pivot = flat + (pitch < 0 ? leg.heel : leg.ball);
  return pivot + rotYZ(pitch, flat - pivot);
}

/// Soft upper limit: d below 0.995 dmax unchanged, then saturating smoothly at dmax.
double softReach(double d, double dmax) {
  const double d0 = 0.995 * dmax;
  return d <= d0 ? d : d0 + (dmax - d0) * std::tanh((d - d0) / (dmax - d0));
}

struct GaitState {
  double transY, transZ;
  Eigen::Matrix3d R0;
  Eigen::Vector2d ankle[2];  // targets (y, z) in the world
  double pitch[2], push[2];  // world foot pitch, toe counter-rotation
  double cycle[2];           // leg cycle fractions
  double swing[2] = {0, 0};  // 0..1: how far the ankle holds `swing_ankle` instead of the pitch
  double swing_ankle = 0;
};

/// Everything of the gait at time t except the leg angles; `height` is the pelvis
/// offset (trans.y without the bob).
GaitState gaitState(double t, const Style& s, const GaitParams& g, double height) {
  const ProceduralReferenceBody& b = proceduralReferenceBody();
  GaitState st;
  const double v = 2 * g.step * g.f;
  const double u0 = g.f * t + s.phase / (2 * kPi);
  const double cL = frac(u0);
  st.transZ = v * t;
  st.transY = height + g.bob * std::cos(4 * kPi * (cL - g.bob_phase));
  const double yaw = -g.yaw * std::cos(2 * kPi * cL);  // left hip forward at left heel strike
  const double roll = g.roll * std::sin(4 * kPi * cL);
  st.R0 = Ry(yaw) * Rz(roll) * Rx(g.tilt);
  for (int side = 0; side < 2; ++side) {
    const LegGeometry& leg = legGeometry(side == 0);
    const double u = u0 + (side == 0 ? 0.0 : 0.5);
    const double n = std::floor(u), c = u - n;
    const double ankleY = b.joints(leg.ankle, 1), ankleZ = b.joints(leg.ankle, 2);
    // Footprint n: the ankle passes under the hip at stance fraction `under`.
    auto print = [&](double k) { return ankleZ + v * (k + g.under * g.beta - s.phase / (2 * kPi) - (side == 0 ? 0.0 : 0.5)) / g.f; };
    st.cycle[side] = c;
    st.pitch[side] = footPitch(g, c);
    st.push[side] = toePitch(g, c);
    if (c < g.beta) {
      st.ankle[side] = plantedAnkle(leg, ankleY, print(n), st.pitch[side]);
    } else {
      const double w = (c - g.beta) / (1 - g.beta);
      const Eigen::Vector2d off = plantedAnkle(leg, ankleY, print(n), footPitch(g, g.beta));
      const Eigen::Vector2d on = plantedAnkle(leg, ankleY, print(n + 1), footPitch(g, 0.0));
      const double along = w - std::sin(2 * kPi * w) / (2 * kPi);  // zero speed at both ends
      // u^2 (1 - u)^m, peaking at lift_peak, zero with zero slope at both ends.
      const double m = 2 / g.lift_peak - 2;
      const double bump = std::pow(w, 2) * std::pow(1 - w, m) /
                          (std::pow(g.lift_peak, 2) * std::pow(1 - g.lift_peak, m));
      st.ankle[side] = off + along * (on - off) + Eigen::Vector2d(g.lift * bump, 0);
    }
  }
  return st;
}

/// World (y, z) of the hip of `leg` for pelvis rotation R0 and translation (0, y, z).
Eigen::Vector2d hipWorld(const LegGeometry& leg, const GaitState& st) {
  const ProceduralReferenceBody& b = proceduralReferenceBody();
  const Eigen::Vector3d pel = b.joints.row(pelvis).transpose();
  const Eigen::Vector3d hip = pel + st.R0 * (b.joints.row(leg.hip).transpose() - pel);
  return {hip.y() + st.transY, hip.z() + st.transZ};
}

/// The largest pelvis offset for which every ankle target (stance and swing) is
/// reachable with the knee bent (hip-ankle distance at most 0.99 of the rest
/// length, a knee flexion of at least about 0.25 rad), so the inverse kinematics
/// never saturates.
double gaitHeight(const Style& s, const GaitParams& g) {
  double best = 1e9;
  for (int i = 0; i < 400; ++i) {
    const double t = (i / 400.0) / g.f;
    const GaitState st = gaitState(t, s, g, 0.0);
    for (int side = 0; side < 2; ++side) {
      const LegGeometry& leg = legGeometry(side == 0);
      const Eigen::Vector2d h = hipWorld(leg, st), a = st.ankle[side];
      const double dmax = 0.99 * leg.reach, dz = h.y() - a.y();
      const double dy = std::sqrt(std::max(0.0, dmax * dmax - dz * dz));
      best = std::min(best, a.x() + dy - h.x());
    }
  }
  return best;
}

/// Sets both legs of `p` by two-link inverse kinematics so that each ankle reaches
/// its target with the foot at its world pitch; the pelvis rotation R0 is also set.
void solveLegs(PoseFrame& p, const GaitState& st) {
  p.R[pelvis] = st.R0;
  for (int side = 0; side < 2; ++side) {
    const LegGeometry& leg = legGeometry(side == 0);
    const Eigen::Vector2d H = hipWorld(leg, st);
    const Eigen::Vector2d D = st.ankle[side] - H;
    const double d = std::max(softReach(D.norm(), leg.reach), std::abs(leg.L1 - leg.L2) + 1e-6);
    const double gamma = std::acos(std::clamp((leg.L1 * leg.L1 + d * d - leg.L2 * leg.L2) / (2 * leg.L1 * d), -1.0, 1.0));
    const double th1 = sagittalAngle(D) + gamma;  // knee in front of the hip-ankle line
    const Eigen::Vector2d K = H + leg.L1 * Eigen::Vector2d(-std::cos(th1), std::sin(th1));
    const Eigen::Vector2d A = H + d * D.normalized();
    const double th2 = sagittalAngle(A - K);
    const double a1 = leg.theta1 - th1, a2 = leg.theta2 - th2;  // world Rx angles
    p.R[leg.hip] = st.R0.transpose() * Rx(a1);
    p.R[leg.knee] = kneeRot(a2 - a1);
    const double w = st.swing[side];
    p.R[leg.ankle] = Rx((1 - w) * (st.pitch[side] - a2) + w * st.swing_ankle);
    p.R[side == 0 ? l_foot : r_foot] = Rx(-(1 - w) * st.push[side]);  // toes stay level
  }
}

PoseFrame gait(double t, const Style& s, const GaitParams& g) {
  PoseFrame p;
  GaitState st = gaitState(t, s, g, s.height);
  // In mid-swing the ankle holds a fixed flexion relative to the shin instead of a
  // world pitch.
  for (int side = 0; side < 2; ++side) {
    const double c = st.cycle[side];
    st.swing[side] = c < g.beta ? 0.0 : std::pow(std::sin(kPi * (c - g.beta) / (1 - g.beta)), 2);
  }
  st.swing_ankle = g.swing_ankle;
  solveLegs(p, st);
  for (int side = 0; side < 2; ++side) {
    const Side& sd = side == 0 ? kLeft : kRight;
    const double c = st.cycle[side];
    // The arm swings with the opposite leg.
    const double fwd = g.arm_fwd - g.arm_swing * (1 + sd.sg * s.asym) * std::cos(2 * kPi * (c - 0.5) + kPi);
    p.R[sd.shoulder] = shoulderRot(sd, s.arm_down + (g.arm_fwd > 0.1 ? 0.1 : 0.0), fwd);
    p.R[sd.elbow] = elbowRot(sd, g.elbow + g.elbow_swing * std::pow(rc(2 * kPi * (c - 0.5)), 2));
  }
  const double cL = st.cycle[0];
  const double yaw = -g.yaw * std::cos(2 * kPi * cL);
  const double roll = g.roll * std::sin(4 * kPi * cL);
  setSpine(p.R, g.lean, -roll, -1.6 * yaw);
  p.R[neck] = Rx(-0.5 * (g.tilt + g.lean));
  p.R[head] = Rx(0.03 * std::sin(4 * kPi * cL));
  p.has_height = true;
  p.height = st.transY;
  p.horiz = {0.0, st.transZ};
  return p;
}

PoseFrame walk(double t, const Style& s) { return gait(t, s, gaitParams(false, s)); }
PoseFrame run(double t, const Style& s) { return gait(t, s, gaitParams(true, s)); }
void prepareWalk(Style& s) { s.height = gaitHeight(s, gaitParams(false, s)); }
void prepareRun(Style& s) { s.height = gaitHeight(s, gaitParams(true, s)); }

PoseFrame jump(double t, const Style& s) {
  PoseFrame p;
  const double T = 1.6 / s.speed;
  const double u = t / T + s.phase / (2 * kPi);
  const double cyc = std::floor(u), tau = u - cyc;
  const double t0 = 0.42, t1 = 0.66;  // flight
  const double crouch = s.amp * (window(tau, 0.25, 0.17) + 0.7 * s.bounce * window(tau, 0.76, 0.10));
  const double tuck = window(tau, 0.54, 0.12);
  const double point = 0.5 * window(tau, 0.52, 0.14);
  const double tilt = 0.2 * crouch;
  for (const Side* sd : {&kLeft, &kRight}) {
    const double hip = 0.95 * crouch + 0.25 * tuck;
    const double knee = 1.2 * s.knee * crouch + 0.35 * tuck;
    const double ankle = hip - tilt - knee + point;  // soles flat while crouching
    p.R[sd->hip] = hipRot(*sd, hip, 0.05);
    p.R[sd->knee] = kneeRot(knee);
    p.R[sd->ankle] = ankleRot(*sd, ankle);
    const double fwd = -0.6 * s.arm * window(tau, 0.25, 0.17) + 2.3 * std::min(1.2, s.arm) * window(tau, 0.5, 0.17);
    p.R[sd->shoulder] = shoulderRot(*sd, s.arm_down, fwd);
    p.R[sd->elbow] = elbowRot(*sd, s.elbow + 0.3 * crouch);
  }
  p.R[pelvis] = Rx(tilt);
  setSpine(p.R, 0.3 * crouch + 0.5 * s.lean, 0, 0);
  p.R[neck] = Rx(-0.3 * crouch);
  const double flightT = (t1 - t0) * T;
  p.lift = kGravity * flightT * flightT / 8 * flightArc(tau, t0, t1);
  const double dist = 0.3 * s.travel;  // metres per jump
  p.horiz = {0.0, dist * (cyc + smoothstep((tau - t0) / (t1 - t0)))};
  return p;
}

PoseFrame hop(double t, const Style& s) {
  PoseFrame p;
  const double T = 0.6 / s.speed;
  const double u = t / T + s.phase / (2 * kPi);
  const double cyc = std::floor(u), tau = u - cyc;
  const double t0 = 0.3, t1 = 0.7;
  const double c = s.amp * std::pow(rc(2 * kPi * tau), 2);  // crouch, deepest at landing
  const double tilt = 0.08 + 0.12 * c;
  const Side& stance = s.sg > 0 ? kLeft : kRight;
  const Side& free = s.sg > 0 ? kRight : kLeft;
  {
    const double hip = 0.1 + 0.5 * c, knee = 0.1 + 0.85 * s.knee * c;
    p.R[stance.hip] = hipRot(stance, hip, 0.0);
    p.R[stance.knee] = kneeRot(knee);
    p.R[stance.ankle] = ankleRot(stance, hip - tilt - knee + 0.35 * window(tau, 0.5, 0.2));
  }
  {
    const double w = 2 * kPi * tau;
    p.R[free.hip] = hipRot(free, 0.45 + 0.1 * std::sin(w), 0.05);
    p.R[free.knee] = kneeRot(1.2 * s.knee + 0.15 * std::sin(w + 1));
    p.R[free.ankle] = ankleRot(free, 0.3);
  }
  for (const Side* sd : {&kLeft, &kRight}) {
    const double fwd = 0.3 + 0.35 * s.arm * (1 - c);
    p.R[sd->shoulder] = shoulderRot(*sd, 0.95 + 0.1 * std::sin(2 * kPi * tau + sd->sg), fwd);
    p.R[sd->elbow] = elbowRot(*sd, 0.3 + s.elbow);
  }
  p.R[pelvis] = Rz(-0.06 * stance.sg) * Rx(tilt);
  setSpine(p.R, 0.1 * c + s.lean, 0.08 * stance.sg, 0);
  const double flightT = (t1 - t0) * T;
  p.lift = kGravity * flightT * flightT / 8 * flightArc(tau, t0, t1);
  const double dist = 0.2 * s.travel;
  p.horiz = {0.0, dist * (cyc + smoothstep((tau - t0) / (t1 - t0)))};
  return p;
}

PoseFrame jumpingJacks(double t, const Style& s) {
  PoseFrame p;
  const double T = 0.9 / s.speed;
  const double ph = 2 * kPi * t / T + s.phase;
  const double open = 0.5 * (1 - std::cos(ph));
  const double land = std::pow(std::cos(ph), 2);      // at the closed and the open extreme
  const double flight = std::pow(std::sin(ph), 4);    // between them
  const double up = std::min(1.35, 0.2 + 1.1 * s.arm);
  for (const Side* sd : {&kLeft, &kRight}) {
    const double abd = 0.28 * s.amp * open;
    const double knee = 0.08 + 0.25 * s.knee * land;
    const double hip = 0.4 * knee;
    p.R[sd->hip] = hipRot(*sd, hip, abd);
    p.R[sd->knee] = kneeRot(knee);
    p.R[sd->ankle] = ankleRot(*sd, hip - knee + 0.25 * flight, abd);
    p.R[sd->shoulder] = shoulderRot(*sd, s.arm_down - (s.arm_down + up) * open, 0.1);
    p.R[sd->elbow] = elbowRot(*sd, 0.5 * s.elbow + 0.1 * open);
    p.R[sd->collar] = collarRot(*sd, 0.15 * open, 0);
  }
  setSpine(p.R, 0.5 * s.lean, 0, 0);
  p.lift = 0.06 * s.bounce * flight;
  return p;
}

PoseFrame punch(double t, const Style& s) {
  PoseFrame p;
  const double T = 0.75 / s.speed;  // one punch
  const double u = t / T + s.phase / (2 * kPi);
  const long long n = (long long)std::floor(u);
  const double tau = u - double(n);
  const int arm = s.pattern[((n % 4) + 4) % 4];
  const double e = window(tau, 0.4, 0.3);     // extension of the punching arm
  const double lead = s.sg;                   // +1: left foot and fist in front
  const double punchSg = arm == 0 ? 1.0 : -1.0;
  const double yaw = -0.35 * lead - 0.18 * punchSg * e;
  const double tilt = 0.1;
  for (const Side* sd : {&kLeft, &kRight}) {
    const double ext = sd->sg == punchSg ? e * std::min(1.0, s.amp) : 0.0;
    const double guardFwd = 0.55 + 0.15 * s.w[0];
    p.R[sd->shoulder] = shoulderRot(*sd, 1.3 + (1.5 - 1.3) * ext, guardFwd + (1.5 - guardFwd) * ext,
                                    0.4 * ext);
    p.R[sd->elbow] = elbowRot(*sd, (2.0 + 0.2 * s.w[1]) * (1 - ext) + 0.1 * ext);
    p.R[sd->collar] = collarRot(*sd, 0.05, 0.25 * ext);
  }
  // Feet planted a stance apart, the back heel raised; the knees bounce.
  const ProceduralReferenceBody& b = proceduralReferenceBody();
  GaitState st;
  st.R0 = Ry(yaw) * Rx(tilt);
  st.transZ = 0.05 * std::sin(2 * kPi * t / (4 * T) + s.phase);
  for (int side = 0; side < 2; ++side) {
    const LegGeometry& leg = legGeometry(side == 0);
    const bool front = (side == 0 ? 1.0 : -1.0) == lead;
    st.pitch[side] = st.push[side] = front ? 0.0 : 0.35;
    st.cycle[side] = 0;
    st.ankle[side] = plantedAnkle(leg, b.joints(leg.ankle, 1), b.joints(leg.ankle, 2) + (front ? 0.17 : -0.23),
                                  st.pitch[side]);
  }
  // Pelvis height: both legs bent to a hip-ankle distance of `reach` (softly the
  // lower of the two heights).
  st.transY = 0;
  const double reach = 0.982 - 0.008 * rc(4 * kPi * t * s.speed);
  Eigen::VectorXd heights(2);
  for (int side = 0; side < 2; ++side) {
    const LegGeometry& leg = legGeometry(side == 0);
    const Eigen::Vector2d h = hipWorld(leg, st), a = st.ankle[side];
    const double dmax = reach * leg.reach, dz = h.y() - a.y();
    heights[side] = a.x() + std::sqrt(std::max(0.0, dmax * dmax - dz * dz)) - h.x();
  }
  st.transY = softMin(heights, 0.005);
  solveLegs(p, st);
  p.has_height = true;
  p.height = st.transY;
  const double twist = -0.4 * punchSg * e * std::min(1.0, s.amp);
  setSpine(p.R, 0.1 + s.lean, 0, twist);
  p.R[neck] = Ry(-0.6 * (yaw + twist)) * Rx(-0.1);
  p.horiz = {0.0, st.transZ};
  return p;
}

PoseFrame dance(double t, const Style& s) {
  PoseFrame p;
  const double b = (1.7 + 0.5 * s.w[0]) * s.speed;  // beats per second
  const double be = 2 * kPi * b * t + s.phase;
  const double bounceW = 0.4 + 0.6 * s.w[1], stepW = s.w[2], waveW = 0.5 + 0.5 * s.w[3],
               twistW = s.w[4];
  const double sway = std::sin(0.5 * be);
  for (const Side* sd : {&kLeft, &kRight}) {
    const double sideStep = stepW * 0.15 * std::pow(std::max(0.0, sd->sg * sway), 2);
    const double knee = 0.15 + 0.35 * bounceW * s.knee * rc(be);
    const double hip = 0.5 * knee;
    p.R[sd->hip] = hipRot(*sd, hip, 0.06 + sideStep);
    p.R[sd->knee] = kneeRot(knee);
    p.R[sd->ankle] = ankleRot(*sd, hip - knee, 0.06 + sideStep);
    const double o = sd->sg > 0 ? 0.0 : kPi;  // arms in counter-phase
    const double down = 0.9 + 0.6 * waveW * s.arm * std::sin(0.5 * be + o + 0.5);
    const double fwd = 0.6 + 0.6 * waveW * std::sin(be + o + 1.3 * s.w[5]);
    const double elbow = 0.9 + 0.6 * std::sin(be + o + 2.0);
    p.R[sd->shoulder] = shoulderRot(*sd, down, fwd, 0.3 * std::sin(be + o));
    p.R[sd->elbow] = elbowRot(*sd, elbow);
    p.R[sd->wrist] = Rz(0.3 * std::sin(be + o + 1.0));
    p.R[sd->collar] = collarRot(*sd, 0.08 * rc(be + o), 0);
  }
  const double roll = 0.08 * sway;
  const double yaw = 0.3 * twistW * std::sin(0.25 * be);
  p.R[pelvis] = Ry(yaw) * Rz(roll);
  setSpine(p.R, s.lean + 0.05 * std::sin(be), -1.2 * roll, -0.5 * yaw);
  p.R[neck] = Rz(0.5 * roll);
  p.R[head] = Rx(0.12 * std::sin(be));
  p.horiz = {0.06 * stepW * sway, 0.0};
  return p;
}

struct MotionDef {
  const char* name;
  PoseFrame (*gen)(double, const Style&);
  void (*prepare)(Style&);  // per-subject precomputation, or null
};

const std::vector<MotionDef>& motionDefs() {
  static const std::vector<MotionDef> defs = {
      {"walk", walk, prepareWalk}, {"run", run, prepareRun},   {"jump", jump, nullptr},
      {"jumping_jacks", jumpingJacks, nullptr},                {"punch", punch, nullptr},
      {"hop", hop, nullptr},       {"dance", dance, nullptr},
  };
  return defs;
}

/// World positions of the sole points for local rotations R, root at the origin
/// offset (trans = 0): SMPL's forward kinematics restricted to the joint chain.
void solePoints(const ProceduralReferenceBody& body, const std::array<Eigen::Matrix3d, kJoints>& R,
                Eigen::Matrix<double, 6, 3>& out) {
  const std::vector<int>& parents = smplSkeleton().parents;
  std::array<Eigen::Matrix3d, kJoints> G;
  std::array<Eigen::Vector3d, kJoints> pos;
  for (int j = 0; j < kJoints; ++j) {
    const Eigen::Vector3d rest = body.joints.row(j).transpose();
    int pj = parents[size_t(j)];
    if (pj < 0) {
      G[size_t(j)] = R[size_t(j)];
      pos[size_t(j)] = rest;
    } else {
      G[size_t(j)] = G[size_t(pj)] * R[size_t(j)];
      pos[size_t(j)] = pos[size_t(pj)] + G[size_t(pj)] * (rest - body.joints.row(pj).transpose());
    }
  }
  for (int i = 0; i < 6; ++i) {
    int j = body.sole_joints[size_t(i)];
    out.row(i) = (pos[size_t(j)] + G[size_t(j)] * (body.sole_points.row(i) - body.joints.row(j)).transpose())
                     .transpose();
  }
}


}  // namespace

const ProceduralReferenceBody& proceduralReferenceBody() {
  static const ProceduralReferenceBody body = [] {
    ProceduralReferenceBody b;
    b.joints.resize(kJoints, 3);
    // SMPL-like proportions: hip-knee 0.38 m, knee-ankle 0.42 m, shoulder-elbow 0.26 m.
    b.joints << 0.000, -0.223, 0.028,    // pelvis
        0.068, -0.315, 0.022,            // left_hip
        -0.068, -0.315, 0.022,           // right_hip
        0.000, -0.105, 0.012,            // spine1
        0.105, -0.697, 0.014,            // left_knee
        -0.105, -0.697, 0.014,           // right_knee
        0.000, 0.030, 0.020,             // spine2
        0.089, -1.116, -0.026,           // left_ankle
        -0.089, -1.116, -0.026,          // right_ankle
        0.000, 0.084, 0.031,             // spine3
        0.119, -1.165, 0.103,            // left_foot
        -0.119, -1.165, 0.103,           // right_foot
        0.000, 0.290, -0.002,            // neck
        0.078, 0.201, -0.016,            // left_collar
        -0.078, 0.201, -0.016,           // right_collar
        0.004, 0.355, 0.050,             // head
        0.172, 0.228, -0.012,            // left_shoulder
        -0.172, 0.228, -0.012,           // right_shoulder
        0.431, 0.214, -0.035,            // left_elbow
        -0.431, 0.214, -0.035,           // right_elbow
        0.688, 0.221, -0.039,            // left_wrist
        -0.688, 0.221, -0.039,           // right_wrist
        0.770, 0.213, -0.048,            // left_hand
        -0.770, 0.213, -0.048;           // right_hand
    b.sole_joints = {l_ankle, l_foot, l_foot, r_ankle, r_foot, r_foot};
    b.sole_points.resize(6, 3);
    for (int side = 0; side < 2; ++side) {
      const Eigen::RowVector3d ankle = b.joints.row(side == 0 ? l_ankle : r_ankle);
      const Eigen::RowVector3d foot = b.joints.row(side == 0 ? l_foot : r_foot);
      b.sole_points.row(3 * side + 0) = ankle + Eigen::RowVector3d(0, -0.079, -0.06);  // heel
      b.sole_points.row(3 * side + 1) = foot + Eigen::RowVector3d(0, -0.030, 0.0);     // ball
      b.sole_points.row(3 * side + 2) = foot + Eigen::RowVector3d(0, -0.030, 0.07);    // toe
    }
    b.ground_y = b.sole_points.col(1).minCoeff();
    return b;
  }();
  return body;
}

RowMatrixXd groundedTranslation(const RowMatrixXd& poses, double softness) {
  TRJ_ASSERT(poses.cols() == 3 * kJoints, "groundedTranslation needs 72 pose columns");
  const ProceduralReferenceBody& body = proceduralReferenceBody();
  const std::vector<int>& parents = smplSkeleton().parents;
  // Contact points: the six sole points, and the front of each knee (5 cm in front
  // of and below the joint, in the shin's frame) so that kneeling rests on the knee.
  auto contacts = [&](const std::array<Eigen::Matrix3d, kJoints>& R) {
    Eigen::Matrix<double, 6, 3> sole;
    solePoints(body, R, sole);
    std::array<Eigen::Matrix3d, kJoints> G;
    std::array<Eigen::Vector3d, kJoints> pos;
    for (int j = 0; j < kJoints; ++j) {
      const int pj = parents[size_t(j)];
      const Eigen::Vector3d rest = body.joints.row(j).transpose();
      G[size_t(j)] = pj < 0 ? R[size_t(j)] : G[size_t(pj)] * R[size_t(j)];
      pos[size_t(j)] = pj < 0 ? rest : Eigen::Vector3d(pos[size_t(pj)] + G[size_t(pj)] * (rest - body.joints.row(pj).transpose()));
    }
    Eigen::VectorXd y(8);
    for (int i = 0; i < 6; ++i) y[i] = sole(i, 1);
    for (int k = 0; k < 2; ++k) {
      const int knee = k == 0 ? l_knee : r_knee;
      y[6 + k] = (pos[size_t(knee)] + G[size_t(knee)] * Eigen::Vector3d(0, -0.03, 0.05)).y();
    }
    return y;
  };
  std::array<Eigen::Matrix3d, kJoints> R;
  R.fill(Eigen::Matrix3d::Identity());
  const double restLow = softMin(contacts(R), softness);
  RowMatrixXd trans = RowMatrixXd::Zero(poses.rows(), 3);
  for (Eigen::Index t = 0; t < poses.rows(); ++t) {
    for (int j = 0; j < kJoints; ++j) R[size_t(j)] = axisAngleToMatrix(poses.row(t).segment<3>(3 * j).transpose());
    trans(t, 1) = restLow - softMin(contacts(R), softness);
  }
  return trans;
}

std::vector<std::string> proceduralMotionNames() {
  std::vector<std::string> names;
  for (const MotionDef& d : motionDefs()) names.push_back(d.name);
  return names;
}

Motion makeProceduralMotion(const std::string& name, const ProceduralMotionOptions& o) {
  const MotionDef* def = nullptr;
  for (const MotionDef& d : motionDefs())
    if (name == d.name) def = &d;
  if (!def) {
    std::string list;
    for (const std::string& n : proceduralMotionNames()) list += (list.empty() ? "" : ", ") + n;
    throw InputError("procedural motion '" + name + "'", "unknown (valid: " + list + ")");
  }
  const std::string where = "procedural motion '" + name + "' options";
  if (o.frames < 1) throw InputError(where, "frames must be at least 1, got " + std::to_string(o.frames));
  if (!(std::isfinite(o.fps) && o.fps > 0)) throw InputError(where, "fps must be positive");
  if (o.hold_frames < 0) throw InputError(where, "hold_frames must not be negative");
  if (!(std::isfinite(o.ease_seconds) && o.ease_seconds >= 0))
    throw InputError(where, "ease_seconds must not be negative");
  if (!(std::isfinite(o.variation) && o.variation >= 0 && o.variation <= 2))
    throw InputError(where, "variation must lie in [0, 2], got " + std::to_string(o.variation));

  Style style = drawStyle(o.seed, name, o.variation);
  if (def->prepare) def->prepare(style);
  const ProceduralReferenceBody& body = proceduralReferenceBody();
  const int N = o.frames + o.hold_frames;
  const int ease = o.hold_frames == 0 ? 0
                                      : std::clamp(int(std::lround(o.ease_seconds * o.fps)), 1, o.hold_frames);

  Motion m;
  m.skeleton = smplSkeleton();
  m.fps = o.fps;
  m.name = name;
  m.category = name;
  m.poses.resize(N, 3 * kJoints);
  m.trans.resize(N, 3);

  // Vertical: the lowest sole point on the ground, plus the flight height above it
  // (the gaits plan their height; their offset above the ground is kept the same
  // way). The lowest point is a soft minimum, smooth when the lowest point changes
  // from heel to toe; relative to the rest pose, so that trans.y = 0 at rest.
  // The fade into the rest pose softens the minimum further (kSoftFade), since the
  // straightening legs change the lowest point quickly.
  constexpr double kSoft = 0.002, kSoftFade = 0.006;  // metres
  Eigen::Matrix<double, 6, 3> sole, restSole;
  std::array<Eigen::Matrix3d, kJoints> rest;
  rest.fill(Eigen::Matrix3d::Identity());
  solePoints(body, rest, restSole);
  auto groundOffset = [&](const std::array<Eigen::Matrix3d, kJoints>& R, double tau) {
    solePoints(body, R, sole);
    return softMin(restSole.col(1), tau) - softMin(sole.col(1), tau);  // 0 at rest
  };

  Eigen::Vector2d prevHoriz = Eigen::Vector2d::Zero(), xz = Eigen::Vector2d::Zero();
  double clock = 0;  // time of the activity; it slows down during the fade
  for (int k = 0; k < N; ++k) {
    // After the activity, fade into the rest pose (identity rotations) and stay,
    // while the activity itself slows to a halt.
    const double s = k < o.frames ? 0.0 : smoothstep(double(k - o.frames + 1) / ease);
    if (k > 0) clock += (1 - s) / o.fps;
    PoseFrame p = def->gen(clock, style);
    const double tau = kSoft + s * (kSoftFade - kSoft);
    // Height above the ground of this instant of the activity.
    const double above = p.has_height ? p.height - groundOffset(p.R, tau) : p.lift;
    for (int j = 0; j < kJoints; ++j) {
      if (s > 0) {
        Eigen::Quaterniond q(p.R[size_t(j)]);
        p.R[size_t(j)] = q.slerp(s, Eigen::Quaterniond::Identity()).toRotationMatrix();
      }
      m.poses.row(k).segment<3>(3 * j) = matrixToAxisAngle(p.R[size_t(j)]).transpose();
    }
    const double y = (p.has_height && s == 0) ? p.height
                                              : groundOffset(p.R, tau) + (1 - s) * above;
    if (k > 0) xz += p.horiz - prevHoriz;
    prevHoriz = p.horiz;
    m.trans.row(k) << xz.x(), y, xz.y();
  }
  TRJ_ASSERT(m.poses.allFinite() && m.trans.allFinite(), "procedural motion is not finite");
  return m;
}

}  // namespace trj
