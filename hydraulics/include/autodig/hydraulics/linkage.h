// Linkage: cylinder encoder position <-> URDF joint angle, both ways, closed form, as the real
// machine's runtime relates them (MACHINE-FACTS.md, "From sensors to joint angles").
//
// The runtime uses each reported sensor angle, in radians, directly as the URDF joint value:
//  - boom:   the potentiometer angle; no pin positions are published, so the map is a polynomial
//            in the encoder length fitted to the logged sweep (`autodig calibrate`): the angle
//            GROWS as the cylinder lengthens (about 0.62 deg/mm; a larger boom angle raises it);
//  - stick:  law of cosines, L = 250 mm + encoder, sides 420 / 120 mm, theta opposite L, and the
//            joint is 180 deg - theta (falls from ~160 deg at 60 mm to ~73 deg at 220 mm);
//  - bucket: the potentiometer angle, a fitted polynomial like the boom's: the angle FALLS as the
//            cylinder lengthens (about -1.02 deg/mm; short = open, long = curled).
// Swing has no linkage: its "cylinder position" is the yaw itself, so every function below is
// also defined for core::kSwing (identity map).
#pragma once

#include <array>
#include <string>

#include "autodig/core/axes.h"

namespace autodig::hydraulics {

// Triangle linkage. theta = angle at the joint between the two pin radii, opposite the
// cylinder: L^2 = a^2 + b^2 - 2ab cos(theta). Joint angle = offset + joint_sign * theta.
struct TriangleLinkageParams {
  // Joint axis to the cylinder's two pins [m].
  double a_m = 0.42;
  double b_m = 0.12;
  // Pin-to-pin cylinder length at encoder reading 0 [m]: L = l0 + encoder.
  double l0_m = 0.25;
  // URDF joint angle = offset_rad + joint_sign * theta [rad].
  double offset_rad = core::kPi;
  // +1: the joint angle grows with theta (and the cylinder length); -1: it falls.
  int joint_sign = -1;
  // Encoder range of the stroke [m] (the firmware's stroke limits).
  double stroke_min_m = 0.060;
  double stroke_max_m = 0.220;

  template <class A>
  void Serialize(A* a) {
    a->Visit("a_m", &a_m, 0.005, 2.0);
    a->Visit("b_m", &b_m, 0.005, 2.0);
    a->Visit("l0_m", &l0_m, 0.0, 2.0);
    a->Visit("offset_rad", &offset_rad, -2.0 * core::kPi, 2.0 * core::kPi);
    a->Visit("joint_sign", &joint_sign, -1, 1);
    a->Visit("stroke_min_m", &stroke_min_m, 0.0, 1.0);
    a->Visit("stroke_max_m", &stroke_max_m, 0.0, 1.0);
  }
};

// A sensor map fitted to logged sweeps: joint [rad] = c0 + c1 e + c2 e^2, e = encoder [m]. Must be
// strictly monotonic over the stroke (and a margin beyond it, see Linkage::Check).
struct PolyLinkageParams {
  // c0 [rad], c1 [rad/m], c2 [rad/m^2].
  std::array<double, 3> coeffs{0.0, 10.0, 0.0};
  double stroke_min_m = 0.060;
  double stroke_max_m = 0.160;

  template <class A>
  void Serialize(A* a) {
    a->Visit("coeffs", &coeffs, -1e5, 1e5);
    a->Visit("stroke_min_m", &stroke_min_m, 0.0, 1.0);
    a->Visit("stroke_max_m", &stroke_max_m, 0.0, 1.0);
  }
};

// The runtime's normalized cylinder units: n = 1 - 2 (L - lo) / (hi - lo), clamped to [-1, 1], so
// n = +1 at the SHORT end (MACHINE-FACTS: boom 70-190, stick 60-210, bucket 60-170 mm). Fixed
// Dig's and Fixed Dump's set-points are in these units.
struct NormalizedUnitsParams {
  // [boom, stick, bucket] encoder lengths at n = +1 (lo) and n = -1 (hi) [m].
  std::array<double, 3> lo_m{0.070, 0.060, 0.060};
  std::array<double, 3> hi_m{0.190, 0.210, 0.170};

  template <class A>
  void Serialize(A* a) {
    a->Visit("lo_m", &lo_m, 0.0, 1.0);
    a->Visit("hi_m", &hi_m, 0.0, 1.0);
  }
};

struct LinkageParams {
  // Defaults: `autodig calibrate --sweeps assets/data/real-machine` (the real sweeps).
  // Boom: angle [deg] = 0.62118 L [mm] - 41.040, 80-190 mm.
  PolyLinkageParams boom{{-0.7162793, 10.841684, 0.0}, 0.080, 0.190};
  TriangleLinkageParams stick{0.42, 0.12, 0.25, core::kPi, -1, 0.060, 0.220};
  // Bucket: angle [deg] = 275.098 - 0.99148 L [mm], 60-160 mm.
  PolyLinkageParams bucket{{4.8013715, -17.304576, 0.0}, 0.060, 0.160};
  NormalizedUnitsParams normalized;
  // Swing range, symmetric about straight ahead [rad] (MACHINE-FACTS: +-110 deg).
  double swing_limit_rad = core::DegToRad(110.0);

  template <class A>
  void Serialize(A* a) {
    a->Visit("boom", &boom);
    a->Visit("stick", &stick);
    a->Visit("bucket", &bucket);
    a->Visit("normalized", &normalized);
    a->Visit("swing_limit_rad", &swing_limit_rad, 0.0, core::kPi);
  }
};

// Immutable, cheap to copy; every query is closed form, does not allocate and does not throw.
// Queries outside the stroke are answered by the same geometry as long as it closes (beyond, the
// nearest closing configuration); the results are only guaranteed monotonic inside the stroke.
class Linkage {
 public:
  // Throws std::invalid_argument (message names the `linkage.<axis>` key) if a map is not
  // strictly monotonic over its stroke, the triangle does not close or passes near a singular
  // position within its stroke, or the normalized ranges are empty.
  explicit Linkage(const LinkageParams& params);

  // Empty if the params describe a valid linkage, otherwise why not (names the key).
  static std::string Check(const LinkageParams& params);

  // Encoder position [m] -> URDF joint angle [rad]. Swing: identity (yaw).
  double JointFromCylinder(core::Axis axis, double cyl_pos_m) const;
  // URDF joint angle [rad] -> encoder position [m]. Swing: identity.
  double CylinderFromJoint(core::Axis axis, double joint_rad) const;
  // dL/dq at a joint angle [m/rad] (exact, from velocity analysis). By virtual work an
  // external joint torque tau [N m] (positive in the +q sense) equals a cylinder force
  // tau / DlDq [N] pushing toward lengthening: LoadFraction's external_load. Swing: 1.
  double DlDq(core::Axis axis, double joint_rad) const;

  // Encoder stroke [m] (swing: -+swing_limit_rad).
  double StrokeMin(core::Axis axis) const;
  double StrokeMax(core::Axis axis) const;
  // Joint range over the stroke [rad], JointMin < JointMax whatever the linkage's sense.
  double JointMin(core::Axis axis) const { return joint_min_[axis]; }
  double JointMax(core::Axis axis) const { return joint_max_[axis]; }

  // The stick angle the STM32 reports (telemetry arm_angle_deg, here in rad): 180 deg - theta.
  double StickReportedAngle(double stick_cyl_pos_m) const;

  // The runtime's normalized units (NormalizedUnitsParams): +1 at the short end, clamped to
  // [-1, 1]; a positive normalized velocity shortens the cylinder. Swing: yaw / swing limit.
  double Normalize(core::Axis axis, double cyl_pos_m) const;
  // Inverse of Normalize inside [-1, 1] (not clamped).
  double Denormalize(core::Axis axis, double normalized) const;
  // d(normalized) / d(encoder) [1/m] (negative for the cylinders; swing 1 / limit).
  double NormalizedPerMetre(core::Axis axis) const;

  const LinkageParams& params() const { return p_; }

 private:
  double TriangleTheta(const TriangleLinkageParams& t, double cyl_pos_m) const;

  LinkageParams p_;
  core::AxisArray joint_min_{};
  core::AxisArray joint_max_{};
};

}  // namespace autodig::hydraulics
