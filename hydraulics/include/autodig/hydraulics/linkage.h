// Linkage geometry: cylinder encoder position <-> URDF joint angle, both ways, closed form.
//
// Boom and stick are triangles (cylinder between two pins at distances a and b from the joint
// axis, law of cosines); the bucket is the standard excavator four-bar (cylinder from the stick
// to a rocker pivoted on the stick, a coupler from the rocker tip to a pin on the bucket).
// Joint angles are those of boom_joint, arm_joint and bucket_joint (URDF axis (0,-1,0): a
// positive angle raises the link's x axis). Swing has no linkage: its "cylinder position" is the
// yaw itself, so every function below is also defined for core::kSwing (identity map).
//
// This machine's conventions (MACHINE-FACTS.md and the issue):
//  - boom:   lengthening the cylinder LOWERS the boom (joint ~+1.13 rad at 80 mm to ~-0.17 at
//            190 mm);
//  - stick:  L = 250 mm + encoder, sides 420 / 120 mm, joint = theta + 0.55 rad (lengthening
//            moves the stick out, ~0.90 rad at 60 mm to ~2.42 rad at 220 mm); the STM32 reports
//            180 deg - theta;
//  - bucket: lengthening the cylinder OPENS the bucket (joint ~1.70 rad at 60 mm, curled, to
//            ~4.30 rad at 160 mm, open).
#pragma once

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
  double offset_rad = 0.55;
  // +1: lengthening raises the joint angle; -1: lowers it.
  int joint_sign = 1;
  // Encoder range of the stroke [m].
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

// Bucket four-bar, in the arm_link frame's x-z plane (x from the stick pivot toward the bucket
// pivot, z = arm_link z; in-plane angles counter-clockwise from x toward z, which is the
// positive sense of the URDF joints). Points: C cylinder base on the stick, G rocker pivot on
// the stick, B bucket pivot, R rocker tip (cylinder rod and coupler pin), K coupler pin on the
// bucket. |R-G| = rocker, |R-K| = coupler, |K-B| = crank, |R-C| = L = l0 + encoder, and the
// direction of K-B is at (bucket joint angle + crank_angle_offset).
struct FourBarLinkageParams {
  double bucket_pivot_x_m = 0.35;
  double bucket_pivot_z_m = 0.0;
  double cylinder_base_x_m = 0.035;
  double cylinder_base_z_m = -0.020;
  double rocker_pivot_x_m = 0.326;
  double rocker_pivot_z_m = 0.036;
  double rocker_length_m = 0.084;
  double coupler_length_m = 0.048;
  double crank_length_m = 0.042;
  // Angle of K-B in the plane minus the bucket joint angle [rad].
  double crank_angle_offset_rad = -4.0758;
  double l0_m = 0.1769;
  double stroke_min_m = 0.060;
  double stroke_max_m = 0.160;
  // Which of the two circle intersections is the machine's assembly (+1/-1): the sign of
  // cross(G-C, R-C) for the rocker tip and of cross(B-R, K-R) for the bucket pin.
  int rocker_branch = -1;
  int crank_branch = -1;

  template <class A>
  void Serialize(A* a) {
    a->Visit("bucket_pivot_x_m", &bucket_pivot_x_m, -2.0, 2.0);
    a->Visit("bucket_pivot_z_m", &bucket_pivot_z_m, -2.0, 2.0);
    a->Visit("cylinder_base_x_m", &cylinder_base_x_m, -2.0, 2.0);
    a->Visit("cylinder_base_z_m", &cylinder_base_z_m, -2.0, 2.0);
    a->Visit("rocker_pivot_x_m", &rocker_pivot_x_m, -2.0, 2.0);
    a->Visit("rocker_pivot_z_m", &rocker_pivot_z_m, -2.0, 2.0);
    a->Visit("rocker_length_m", &rocker_length_m, 0.005, 1.0);
    a->Visit("coupler_length_m", &coupler_length_m, 0.005, 1.0);
    a->Visit("crank_length_m", &crank_length_m, 0.005, 1.0);
    a->Visit("crank_angle_offset_rad", &crank_angle_offset_rad, -4.0 * core::kPi, 4.0 * core::kPi);
    a->Visit("l0_m", &l0_m, 0.0, 2.0);
    a->Visit("stroke_min_m", &stroke_min_m, 0.0, 1.0);
    a->Visit("stroke_max_m", &stroke_max_m, 0.0, 1.0);
    a->Visit("rocker_branch", &rocker_branch, -1, 1);
    a->Visit("crank_branch", &crank_branch, -1, 1);
  }
};

struct LinkageParams {
  TriangleLinkageParams boom{0.30, 0.10, 0.18978553, 2.23, -1, 0.080, 0.190};
  TriangleLinkageParams stick{0.42, 0.12, 0.25, 0.55, 1, 0.060, 0.220};
  FourBarLinkageParams bucket;
  // Swing range, symmetric about straight ahead [rad] (MACHINE-FACTS: +-110 deg).
  double swing_limit_rad = core::DegToRad(110.0);

  template <class A>
  void Serialize(A* a) {
    a->Visit("boom", &boom);
    a->Visit("stick", &stick);
    a->Visit("bucket", &bucket);
    a->Visit("swing_limit_rad", &swing_limit_rad, 0.0, core::kPi);
  }
};

// Immutable, cheap to copy; every query is closed form, does not allocate and does not throw.
// Queries outside the stroke are answered by the same geometry as long as it closes (beyond, the
// nearest closing configuration); the results are only guaranteed monotonic inside the stroke.
class Linkage {
 public:
  // Throws std::invalid_argument (message names the `linkage.<axis>` key) if the geometry does
  // not close, is not monotonic, or passes near a singular (toggle) position within a stroke.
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

  // Stroke mapped linearly to [-1, 1] (stroke min -> -1); used by Fixed Dig and observations.
  double Normalize(core::Axis axis, double cyl_pos_m) const;
  double Denormalize(core::Axis axis, double normalized) const;

  const LinkageParams& params() const { return p_; }

 private:
  double TriangleTheta(const TriangleLinkageParams& t, double cyl_pos_m) const;
  double BucketJoint(double cyl_pos_m) const;
  double BucketCylinder(double joint_rad) const;
  double BucketDlDq(double joint_rad) const;

  LinkageParams p_;
  core::AxisArray joint_min_{};
  core::AxisArray joint_max_{};
  // Reference angle the bucket joint is unwrapped around (middle of its range) [rad].
  double bucket_ref_rad_ = 0.0;
  // Branch of the inverse (joint -> cylinder) rocker-tip solution: sign of cross(G-K, R-K).
  int bucket_inverse_branch_ = 1;
};

}  // namespace autodig::hydraulics
